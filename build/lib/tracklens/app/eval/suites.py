"""The evaluation suites: which hues, distances, light levels, colours and scenarios each runs."""

from __future__ import annotations

from dataclasses import dataclass

# Table I colours: OpenCV hue of each simulated ball.
COLOURS: dict[str, int] = {
    "red": 0,
    "orange": 12,
    "yellow": 25,
    "green": 55,
    "cyan": 92,
    "blue": 110,
    "violet": 135,
    "magenta": 155,
    "pink": 170,
}


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    acd_hues: tuple[int, ...]
    acd_distances_m: tuple[float, ...]
    lights: tuple[float, ...]
    table1_colours: tuple[str, ...]
    table1_duration_s: float | None  # None: the whole range run (0.5 to 9 m)
    experiments: tuple[str, ...]
    experiment_duration_s: float | None
    follow_scenarios: tuple[str, ...]
    follow_duration_s: float | None
    seed: int = 0

    def jobs(self) -> int:
        """Units of work, for the progress bar: a still, a ball run or a follower run each."""
        return (
            len(self.acd_hues) * len(self.acd_distances_m) * len(self.lights)
            + len(self.table1_colours) * len(self.lights)
            + len(self.experiments)
            + len(self.follow_scenarios)
        )


LIGHTS = (0.6, 1.0, 1.4)
TWELVE_HUES = tuple(range(0, 180, 15))
ALL_FOLLOW = (
    "known_colour",
    "unknown_colour",
    "blue_blue",
    "red_cones",
    "corridor_turn",
    "obstacles",
    "camera_failure",
)

SUITES: dict[str, Suite] = {
    s.name: s
    for s in (
        Suite(
            "tiny",
            "seconds, for tests: every section on a few frames",
            acd_hues=(0, 90),
            acd_distances_m=(2.0,),
            lights=(1.0,),
            table1_colours=("red",),
            table1_duration_s=3.0,
            experiments=("exp1", "exp2", "exp3"),
            experiment_duration_s=1.5,
            follow_scenarios=("known_colour",),
            follow_duration_s=1.5,
        ),
        Suite(
            "quick",
            "a few minutes on a laptop: every section, 4 Table I colours, 3 follower scenarios",
            acd_hues=TWELVE_HUES,
            acd_distances_m=(1.0, 2.0, 4.0, 6.0),
            lights=LIGHTS,
            table1_colours=("red", "yellow", "blue", "magenta"),
            table1_duration_s=None,
            experiments=("exp1", "exp2", "exp3"),
            experiment_duration_s=None,
            follow_scenarios=("known_colour", "obstacles", "camera_failure"),
            follow_duration_s=None,
        ),
        Suite(
            "full",
            "the complete tables: 18 hues x 7 distances x 3 lights, 9 colours, 7 scenarios",
            acd_hues=tuple(range(0, 180, 10)),
            acd_distances_m=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0),
            lights=LIGHTS,
            table1_colours=tuple(COLOURS),
            table1_duration_s=None,
            experiments=("exp1", "exp2", "exp3"),
            experiment_duration_s=None,
            follow_scenarios=ALL_FOLLOW,
            follow_duration_s=None,
        ),
    )
}
DEFAULT_SUITE = "quick"


def get_suite(name: str) -> Suite:
    try:
        return SUITES[name]
    except KeyError:
        raise ValueError(f"unknown suite {name!r} (known: {', '.join(SUITES)})") from None
