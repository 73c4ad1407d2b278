"""A board against the exact digital solution of its problem, and the real machine's error budget."""
