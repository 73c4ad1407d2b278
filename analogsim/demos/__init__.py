"""The demo gallery (``analogsim demo``): classic problems of the analog
computer, each a board with its problem file in ``patchboards/``.

A demo runs ``check`` (the board against the exact digital solution of its
problem), and with a folder for plots draws the board's computer diagram
and the picture a programmer of the period would have taken off the
machine: a strip chart from the recorder, or a sheet from the X-Y plotter.
``python -m analogsim.cli.gallery`` writes every demo's pictures and
``docs/gallery.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..errors import AnalogsimError, Location, did_you_mean

__all__ = ["Demo", "DemoOutcome", "DEMOS", "run_demo", "demo_board"]


@dataclass(frozen=True)
class Demo:
    name: str
    board: str  # a file of patchboards/
    description: str
    picture: str = "strip"  # "strip": the recorder's strip chart; "xy": the X-Y plotter
    channels: tuple[str, ...] = ()  # strip: the channels (default all); xy: (x, y)
    about: str = ""  # what the picture shows (for the gallery)

    def files(self, folder: Path) -> tuple[Path, Path]:
        """Where the demo's diagram and picture go in ``folder``."""
        return folder / f"{self.name}-diagram.svg", folder / f"{self.name}.png"


DEMOS: dict[str, Demo] = {
    d.name: d
    for d in (
        Demo(
            "harmonic-oscillator", "harmonic_oscillator.board",
            "x'' = -x: two integrators and an inverter in a loop, ten periods",
            about="The first set-up on any analog computer: x = 0.5 cos t and x' = -0.5 sin t, "
            "ten periods without drift.",
        ),
        Demo(
            "damped-oscillator", "damped_oscillator.board",
            "mass-spring-damper x'' = -0.4 x' - 4 x, a coefficient above 1 on a gain-10 input",
            about="The swing decays as exp(-0.2 t); the stiffness 4 is a pot at 0.4 on a gain-10 input.",
        ),
        Demo(
            "mass-spring-damper", "mass_spring_damper.board",
            "a stiff mass-spring-damper scaled by `analogsim scale`, machine time twice the problem's",
            about="The worked example of docs/scaling.md: omega_n = 20 rad/s needs the machine slowed by 2.",
        ),
        Demo(
            "van-der-pol", "van_der_pol.board",
            "Van der Pol oscillator, mu = 1: two multipliers, the swing grows onto its limit cycle",
            picture="xy", channels=("x", "x_d1"),
            about="The phase plane on the X-Y plotter: from x = 0.5 the trace spirals out onto the "
            "limit cycle of amplitude 2.",
        ),
        Demo(
            "lorenz", "lorenz.board",
            "Lorenz system (sigma = 10, beta = 8/3, rho = 28) scaled into ±1, the first 12 s",
            picture="xy", channels=("x", "z"),
            about="The butterfly in the x-z plane. The motion is chaotic, so the check covers the first "
            "12 s only, over which board and digital solution agree to about 3e-4 % of full scale.",
        ),
        Demo(
            "bouncing-ball", "bouncing_ball.board",
            "a ball on a spring-and-dashpot floor: a limiter and a relay comparator",
            picture="xy", channels=("xh", "y"),
            about="The ball's path on the X-Y plotter (height against the sideways distance): each bounce "
            "rises to about 0.63 of the one before (restitution 0.8). The floor is a limiter (the spring) and "
            "a relay comparator (the dashpot, switched in only while the ball is in the floor).",
        ),
        Demo(
            "decay-chain", "decay_chain.board",
            "radioactive decay chain a -> b -> c, three integrators (Bateman's closed form)",
            about="The parent decays, the daughter grows to 0.535 at 4.02 h and decays, the stable "
            "granddaughter collects what is left.",
        ),
        Demo(
            "fig25", "fig25_system_function_w0p1.board",
            "the report's Figure 25: wind-filter system function at omega = 0.1 rad/km, 2 to 20 km",
            channels=("Hr", "Hi", "h"),
            about="Hr and Hi of the time-varying system function as the time base h sweeps the altitude; "
            "the board is the reconstructed Figure 25 (equations (36)-(37) at omega = 0.1).",
        ),
        Demo(
            "fig26", "fig26_system_function_w0p01.board",
            "the report's Figure 26: wind-filter system function at omega = 0.01 rad/km, 2 to 20 km",
            channels=("Hr", "Hi", "h"),
            about="As Figure 25, at the lower frequency (equations (36)-(37) at omega = 0.01).",
        ),
        Demo(
            "track-and-hold", "track_hold.board",
            "a track-and-hold follows 0.8 sin t while cos 2t > 0 and holds it while cos 2t <= 0",
            channels=("s", "u", "ctl"),
            about="The memory of the iterative and hybrid set-ups: a relay comparator turns cos 2t into the "
            "control, and the held output s is a staircase, flat at +-0.8 sin(pi/4) from each hold instant "
            "pi/4 + k pi until the sine comes back to it.",
        ),
        Demo(
            "pendulum-large", "pendulum_large.board",
            "the pendulum released at 150 degrees, theta'' = -sin(theta), the sine from a servo resolver",
            picture="xy", channels=("theta", "omega"),
            about="The phase plane of a swing far beyond the small-angle range: the period is 4 K(sin^2 75 deg) "
            "= 11.07 s against the small-angle 2 pi, and the orbit flattens at its ends, where the pendulum "
            "lingers near the top.",
        ),
        Demo(
            "delay", "delay_demo.board",
            "x'(t) = -x(t - 1) with x = 1 for t <= 0: an integrator and a transport delay, five seconds",
            channels=("x", "xd"),
            about="The delay equation solved exactly, as the method of steps does by hand: the run stops at every "
            "whole second, where the start of the run comes out of the delay again, and x is a polynomial of "
            "one degree more on each second: an oscillation of period 4.70 s that decays as exp(-0.318 t) "
            "(the roots of lambda = -exp(-lambda)).",
        ),
        Demo(
            "division", "division.board",
            "z = x/y by a high-gain amplifier with a multiplier in its feedback, three periods",
            channels=("z", "x", "y"),
            about="Implicit function generation: the amplifier's output takes the value that makes "
            "-x + y z zero, so z = 0.4 cos t / (0.6 + 0.3 sin t), solved at every step of the run.",
        ),
        Demo(
            "square-root", "square_root.board",
            "z = sqrt(x) by a high-gain amplifier squaring its own output, three periods",
            channels=("z", "s"),
            about="The amplifier rests where z^2 = 0.25 + 0.2 sin t on the positive root, the one its "
            "negative feedback makes stable.",
        ),
        Demo(
            "kepler-orbit", "kepler_orbit.board",
            "the Kepler orbit of eccentricity 0.5 in polar form: 1/r by a high-gain amplifier, x and y by resolvers",
            picture="xy", channels=("x", "y"),
            about="The satellite problem of the analog computing textbooks: r'' = h^2/r^3 - mu/r^2 with "
            "theta' = h/r^2, the reciprocal of r an implicit function (a high-gain amplifier with R U in its "
            "feedback), and two resolvers excited by r turning r and theta into x and y: one orbit of "
            "period 2 pi, from perihelion 0.5 out to aphelion 1.5 and back.",
        ),
        Demo(
            "projectile-drag", "projectile_drag.board",
            "a projectile with quadratic drag thrown at 20 m/s and 45 degrees: the speed by a high-gain amplifier",
            picture="xy", channels=("x", "y"),
            about="x'' = -k v x', y'' = -g - k v y' with v = sqrt(x'^2 + y'^2), the square root an implicit "
            "function (a high-gain amplifier squaring its own output): the path is steeper coming down than "
            "going up, and it lands 17.5 m away (40.8 m without drag).",
        ),
        Demo(
            "balloon", "balloon_coupled_ramp.board",
            "balloon-borne platform (a double pendulum) driven by a straight-line support acceleration",
            channels=("theta1", "theta2"),
            about="The platform's two angles under the report's Appendix II straight-line input.",
        ),
    )
}


def demo_board(name: str):
    """The board of the demo called ``name``."""
    from ..netlist import load_board
    from ..io.resources import patchboards_dir

    return load_board(patchboards_dir() / _demo(name).board)


def _demo(name: str) -> Demo:
    if name in DEMOS:
        return DEMOS[name]
    raise AnalogsimError(f"no demo {name!r}{did_you_mean(name, DEMOS)}; the demos: {', '.join(DEMOS)}", Location("analogsim demo"))


@dataclass
class DemoOutcome:
    demo: Demo
    report: object  # analogsim.verify.compare.CheckReport
    files: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return self.report.passed

    def to_text(self) -> str:
        lines = [f"demo {self.demo.name}: {self.demo.description}", self.report.to_text()]
        lines += [f"wrote {f}" for f in self.files]
        return "\n".join(lines)


def run_demo(name: str, plot_dir=None, profile: str | None = None) -> DemoOutcome:
    """Check the demo's board against its problem; with ``plot_dir``, also draw
    its computer diagram (SVG) and its picture (PNG) there."""
    from ..verify.compare import check_board

    demo = _demo(name)
    board = demo_board(name)
    outcome = DemoOutcome(demo, check_board(board, profile=profile))
    if plot_dir is not None:
        outcome.files = [str(p) for p in draw_demo(demo, board, Path(plot_dir), profile=profile)]
    return outcome


def draw_demo(demo: Demo, board, folder: Path, profile: str | None = None) -> list[Path]:
    """The demo's diagram and picture, written into ``folder``."""
    from ..diagram import draw_board
    from ..draw.plot import strip_chart, xy_plot

    folder.mkdir(parents=True, exist_ok=True)
    diagram, picture = demo.files(folder)
    draw_board(board, diagram)
    result = board.run(profile=profile)
    title = board.title
    if demo.picture == "xy":
        xy_plot(result, *demo.channels, picture, title=title)
    else:
        strip_chart(result, picture, channels=list(demo.channels) or None, title=title)
    return [diagram, picture]
