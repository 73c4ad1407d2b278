"""The machine at work: its modes (IC, OP, HOLD), the one solver loop, switching, lamps,
guards, batches, sweeps, ensembles and the result record."""
