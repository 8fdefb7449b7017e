r"""The hardware-like runs' assumptions, in one place: what the paper's arm probably had that our nominal runs lack.

The paper (Sec. V-A) says of its arm only: joint 1 is driven by a DC servo motor through a harmonic drive, joint 2
is passive with an electromagnetic holding brake, the actuator's viscous friction is D1 = 2.2 N m s/rad (Table I),
the sampling interval is 2 ms, and "the friction of the passive joint is negligibly small" (Sec. IV-B). Everything
else below is an assumption, each a plausible value for a 1993 laboratory arm of this size with its reason beside
it. :class:`HardwareAssumptions` holds them;
:data:`ASSUMPTIONS` is the set the main job (``uos reproduce``) runs. :data:`PAPER_FACTS` lists every fact the
paper gives about its arm and its measurements, with its section, beside what our runs use; the paper gives no
sensor resolution, friction level, brake delay or gain value, so none of those is the paper's (:mod:`.sensitivity`
sweeps each over its plausible range).

How the set was chosen, honestly. The first set (:data:`FIRST_ASSUMPTIONS`: joint 1's dry friction 1 / 1.3 N m with
no Stribeck drop, joint 2's encoder 4000 counts/rev) came from the physics alone and left Fig. 6(a), the payload's
6(a) and Fig. 10(a) outside a factor 3 of the paper's numbers (the main job's 3 seeds: fig6a 0.031 mm, x 0.22;
payload6a 0.034 mm, x 0.14; fig10a 1.34 mm, x 4.6). In the steps, with an abrupt drop at breakaway, the integral
drove the measured error down until the arm stuck at a point of joint 2's 0.47 mm cell that was a draw (12 seeds:
median 0.010 mm, range 0.003-0.19 mm); in fig10a joint 1's 1 N m of sliding friction acted as a step disturbance on
the path law from the release on (the launch and the brake were ruled out: :mod:`.release_and_stop`). Session 6's
sweeps (then keeping the breakaway at 1.3 x the sliding level) found no single assumption over its plausible range
that moved all three: fig10a came within 3x only for a sliding friction of 0.1-0.54 N m, where fig6b needed
0.83-1.15 N m. Two physical features the first set lacked were then added, each plausible on its own but with values
the paper does not give: a harmonic drive's friction that falls from its breakaway level as the joint speeds up (the
Stribeck curve, which makes an integral loop hunt), and a finer encoder on the passive joint. Their four values were
found by a search, 44 points over the sliding level, the breakaway, the Stribeck velocity and the encoder (3 seeds
each), of which one landed all six: the set below. The region around it was measured afterwards (``uos reproduce
--budget sweep``: each assumption varied alone, the others as here, a step's sample the median of 3 seeds;
one-dimensional slices, not a map of where the four could lie together: the hunt depends on the drop, breakaway
minus sliding, so the true region is a diagonal band these slices cut across). Where all six land: the breakaway
0.89-1.12 N m, where the region is narrowest (0.8 and 1.2 N m, the neighbouring samples, each leave fig6a outside:
0.038 and 0.53 mm; a drive whose friction drifts by tens of percent with temperature or run-in would leave it); the
sliding level 0.41-0.66 N m; the Stribeck velocity <= 1.9 or 3.2-7.1 mrad/s (3 and 8 mrad/s, the neighbours, leave
fig6a out); the encoder >= 6900 counts (fig6b); the breakaway's and the Stribeck velocity's ranges are interpolated
between the one sample inside and its two outside. The pole, not picked, leaves 9.6-13.6 rad/s.
:data:`ASSUMPTION_SETS` gives each feature's share: with the Stribeck drop alone five entries are within 3x (fig6b
goes out, to 3.8x: the encoder brings it back), with the finer encoder alone the same three as the first set's. So
joint 1's breakaway and sliding levels, its Stribeck velocity and joint 2's resolution are informed by the paper's
numbers, the rest is not. Over 12 seeds fig6a's and fig6b's errors (0.22-0.35 and 0.19-0.23 mm) all lie above the
paper's single 0.14 and 0.08 mm (payload6a's and payload6b's ranges hold the paper's). And the steps' error is where
a slow hunt stands in the last second of the 3 s run: over run lengths of 3, 4, 6 and 10 s (``--budget sweep``, 3
seeds) the medians go fig6a 0.28 / 0.28 / 0.43 / 0.32 mm, fig6b 0.21 / 0.053 / 0.053 / 0.053 mm, payload6a 0.40 /
0.45 / 0.46 / 0.48 mm and payload6b 0.19 / 0.085 / 0.12 / 0.48 mm: 15 of the 16 within 3x (fig6a at 6 s is at
3.04x), but each a sample of a hunt, not a steady level; the paper gives the instant of its 'error after the
convergence' no more than we know its run length.

The runs have **no friction compensation** (the paper reports none): the controller is the nominal one, with the
viscous model of Table I only.

:data:`EFFECTS` are the effects an error budget switches on one at a time (:meth:`HardwareAssumptions.effects`
turns a subset into the run's plant friction, :class:`~underactuated_os.simulation.Hardware` and brake delays).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import asdict, dataclass, replace

from ...model import DryFriction, Robot
from ...simulation import Encoder, Hardware, Motor

__all__ = ["ASSUMPTIONS", "ASSUMPTION_SETS", "CHOSEN_FOR_THE_MATCH", "EFFECTS", "ENCODER_FIELDS", "FIRST_ASSUMPTIONS",
           "FIRST_SET_OUTSIDE", "PAPER_FACTS", "STRIBECK_FIELDS", "HardwareAssumptions", "PaperFact", "RunEffects"]

EFFECTS = ("encoders", "friction", "brake_delay", "torque_noise", "torque_lag")
"""The effects of the error budget, each switched on alone and then all together."""


@dataclass(frozen=True)
class HardwareAssumptions:
    """The assumed hardware of the paper's arm; every field is a stated assumption (the docstring gives why).

    Attributes:
        motor_encoder_counts_per_rev: counts per motor revolution of joint 1's encoder [counts]: a 1000-line
            incremental encoder read in quadrature (x 4), the common encoder of DC servo motors of the period.
        harmonic_drive_ratio: joint 1's harmonic drive, motor revolutions per joint revolution: 100:1, the most
            common ratio of the sizes that give the ~10-50 N m a 0.3 m, 3 kg arm needs (the encoder is on the
            motor, so joint 1 reads 4000 x 100 counts per revolution, 16 urad).
        joint2_encoder_counts_per_rev: counts per revolution of joint 2's encoder [counts]: directly on the passive
            joint's shaft (no gear there: it has no motor), so its resolution is the encoder's own; the passive
            angle enters every row of the law, and an experimenter would fit there a common high-resolution
            encoder of the period, a 4096-line one read in quadrature: 16384 counts per revolution (0.38 mrad,
            0.12 mm at the 0.3 m link's end); picked for the match. (The first set had the motor's 1000-line encoder
            there: 4000 counts, 0.47 mm.)
        velocity_estimate: the joint velocities are the backward differences of the readings over one period (the
            1993 controllers differentiated encoder counts; no observer is reported): ``"difference"``; or
            ``"filtered"`` / ``"observer"`` (:class:`~underactuated_os.simulation.Encoder`'s estimates), with the
            time constant below (the paper does not say how it measured velocity: :mod:`.sensitivity` sweeps both).
        velocity_filter_time_constant_s: the first-order low-pass on the differences of ``"filtered"`` [s] (used
            with that estimate only; 0 with the difference).
        velocity_observer_time_constant_s: the time constant of the double pole of ``"observer"`` (an alpha-beta
            tracker of the readings) [s] (used with that estimate only; 0 with the difference).
        active_coulomb_N_m: joint 1's sliding friction at speed, at the joint [N m]: 0.5 N m, half the
            breakaway. Picked for the match (the module doc), not derived: a drive's friction falling from its
            breakaway as it speeds up is the Stribeck curve it is known for, but the paper gives no level, and the
            first set's guess (sliding 1 N m, breakaway 30 % above) left three entries outside.
        active_static_N_m: joint 1's breakaway friction [N m]: the drive's starting torque at the output, 1 N m
            (of the order of 1 N cm at the input of a 100:1 drive of this size); picked for the match too.
        active_stribeck_rad_s: joint 1's Stribeck velocity at the joint [rad/s]: the speed over which the friction
            falls from its breakaway to its sliding level (:class:`~underactuated_os.model.DryFriction`), 5 mrad/s
            at the joint, 0.5 rad/s (5 rpm) at the motor, an order credible for a greased gear mesh's mixed
            lubrication; picked for the match (3 and 8 mrad/s each leave fig6a outside). 0 is the first set's
            abrupt drop at breakaway.
        passive_coulomb_N_m: joint 2's sliding friction [N m]: its bearings and the released brake's drag; the
            paper calls the passive joint's friction negligibly small and Table I gives none, so a small level:
            0.01 N m (a pair of preloaded ball bearings of this size: a few mN m; a released brake's residual
            drag: of that order too).
        passive_static_N_m: joint 2's breakaway friction [N m]: 50 % above its sliding level.
        brake_release_delay_s: the electromagnetic brake's delay from the release command to the joint coming free
            [s]: such brakes release in 10-30 ms (the armature's air gap and the coil's decay); 20 ms.
        brake_engage_delay_s: its delay from the engage command to the joint locking [s]: 20 ms (the same range;
            the paper notes that this delay keeps the passive joint from stopping at an exact angle).
        brake_release_anticipation_s: how long before the planned path start the paths' release is commanded [s]:
            the brake's nominal (catalogue) release delay, 20 ms: an experimenter who knows the brake is slow (the
            paper does, Sec. II-C) commands the release early by its nominal delay, so that the joint comes free
            where the launch was planned to end; used only with the brake's delay on (an ideal brake is released
            on time). The true delay, ``brake_release_delay_s``, may differ from the nominal one (``--budget
            sweep`` sweeps it with this anticipation fixed).
        torque_noise_std_N_m: Gaussian noise on joint 1's torque, a draw per period [N m]: the servo amplifier's
            current noise and the brushed motor's commutation ripple, about 0.1 % of the ~50 N m range at the
            joint (one step of a 12-bit DAC over +-50 N m is 0.024 N m).
        torque_time_constant_s: joint 1's first-order torque response [s]: a DC motor's electrical time constant
            L/R behind a current amplifier, about 1 ms.
        pole_rad_s: the triple pole of the PID loop of every hardware-like run, steps and paths [rad/s]: the paper
            says only that the gains give a triple root (Sec. V-B) and gives no gain for the path law (eq. (22)); the
            nominal runs' 10 rad/s (a 5 cm step settles in about 1 s with a peak torque of about 30 N m, within what
            a 100:1 harmonic drive of this size delivers).
        step_duration_s: the length of a step's run [s], over whose last second its steady error is taken: the
            nominal runs' 3 s. The paper gives the instant of its "error after the convergence" no more than its
            run length, and with dry friction the arm hunts in a stick-slip cycle slower than that second, so the
            number depends on it (:mod:`.sensitivity` sweeps it, 3-10 s).
        seed: the torque noise's seed.
    """

    motor_encoder_counts_per_rev: int = 4000
    harmonic_drive_ratio: float = 100.0
    joint2_encoder_counts_per_rev: int = 16384
    velocity_estimate: str = "difference"
    velocity_filter_time_constant_s: float = 0.0
    velocity_observer_time_constant_s: float = 0.0
    active_coulomb_N_m: float = 0.5
    active_static_N_m: float = 1.0
    active_stribeck_rad_s: float = 0.005
    passive_coulomb_N_m: float = 0.01
    passive_static_N_m: float = 0.015
    brake_release_delay_s: float = 0.02
    brake_engage_delay_s: float = 0.02
    brake_release_anticipation_s: float = 0.02
    torque_noise_std_N_m: float = 0.05
    torque_time_constant_s: float = 0.001
    pole_rad_s: float = 10.0
    step_duration_s: float = 3.0
    seed: int = 0

    def to_json(self) -> dict:
        """The assumptions as a dict of numbers and strings (``summary.json``)."""
        return asdict(self)

    def resolution_rad(self) -> tuple[float, float]:
        """The joints' position resolution (joint 1, joint 2) [rad]."""
        import math

        return (2 * math.pi / (self.motor_encoder_counts_per_rev * self.harmonic_drive_ratio),
                2 * math.pi / self.joint2_encoder_counts_per_rev)

    def velocity_time_constant_s(self) -> float:
        """The time constant of the velocity estimate in use [s] (the encoders' ``filter_time_constant_s``): the
        filter's with ``"filtered"``, the observer's with ``"observer"``, else 0.
        """
        return {"filtered": self.velocity_filter_time_constant_s,
                "observer": self.velocity_observer_time_constant_s}.get(self.velocity_estimate, 0.0)

    def effects(self, robot: Robot, which: Iterable[str]) -> RunEffects:
        """The plant friction, hardware and brake delays of a run with the effects ``which`` (of :data:`EFFECTS`)
        on ``robot`` (an ``arai2dof``: joint 1 active, joint 2 passive); the others ideal.
        """
        which = set(which)
        unknown = sorted(which - set(EFFECTS))
        if unknown:
            from ...exceptions import InvalidArgument

            raise InvalidArgument("effects", unknown, f"they are not hardware-like effects ({list(EFFECTS)})",
                                  "Name effects among EFFECTS.")
        friction = None
        if "friction" in which:
            active, passive = robot.active_idx, robot.passive_idx
            fc, fs, vs = [0.0] * robot.nv, [0.0] * robot.nv, [0.0] * robot.nv
            for i in active:
                fc[i], fs[i], vs[i] = self.active_coulomb_N_m, self.active_static_N_m, self.active_stribeck_rad_s
            for i in passive:
                fc[i], fs[i] = self.passive_coulomb_N_m, self.passive_static_N_m
            friction = DryFriction.from_levels(robot.nv, coulomb=fc, static=fs, stribeck=vs)
        encoders = Encoder()
        if "encoders" in which:
            v = {"velocity": self.velocity_estimate, "filter_time_constant_s": self.velocity_time_constant_s()}
            encoders = {robot.active_joints[0]: Encoder(self.motor_encoder_counts_per_rev, self.harmonic_drive_ratio,
                                                        **v),
                        robot.passive_joints[0]: Encoder(self.joint2_encoder_counts_per_rev, **v)}
        motor = Motor(noise_std_N_m=self.torque_noise_std_N_m if "torque_noise" in which else 0.0,
                      time_constant_s=self.torque_time_constant_s if "torque_lag" in which else 0.0)
        hardware = Hardware(motors=motor, encoders=encoders, seed=self.seed)
        brake = "brake_delay" in which
        delays = (self.brake_release_delay_s, self.brake_engage_delay_s) if brake else (0.0, 0.0)
        return RunEffects(tuple(e for e in EFFECTS if e in which), friction, hardware, *delays,
                          self.brake_release_anticipation_s if brake else 0.0)


@dataclass(frozen=True)
class RunEffects:
    """What one hardware-like run gets: the plant's dry friction, the hardware, the brake's delays.

    Attributes:
        effects: the effects switched on (in :data:`EFFECTS` order).
        friction: the plant's dry friction (None: none); the controller's model keeps none.
        hardware: the motors and encoders.
        brake_release_delay_s: release delay of the passive brake [s].
        brake_engage_delay_s: engage delay of the passive brake [s].
        brake_release_anticipation_s: how long before the planned release the release is commanded [s] (0 with an
            ideal brake).
    """

    effects: tuple[str, ...]
    friction: DryFriction | None
    hardware: Hardware
    brake_release_delay_s: float
    brake_engage_delay_s: float
    brake_release_anticipation_s: float = 0.0

    def plant(self, plant: Robot) -> Robot:
        """The simulated arm with this run's dry friction (``plant`` itself without)."""
        return plant if self.friction is None else plant.copy(dry_friction=self.friction)


@dataclass(frozen=True)
class PaperFact:
    """One thing the paper states about its experimental arm or how it measured, and what our runs do about it.

    Attributes:
        topic: what it is about.
        paper: what the paper says (quoted or closely paraphrased).
        where: the section, table or equation.
        ours: what the hardware-like runs use, and whether it is the paper's value or our assumption.
    """

    topic: str
    paper: str
    where: str
    ours: str


ASSUMPTIONS = HardwareAssumptions()
"""The assumptions of the main job's hardware-like runs."""
FIRST_ASSUMPTIONS = replace(ASSUMPTIONS, joint2_encoder_counts_per_rev=4000, active_coulomb_N_m=1.0,
                            active_static_N_m=1.3, active_stribeck_rad_s=0.0)
"""The first set, from the physics alone (see the module doc): joint 1's friction 1 / 1.3 N m dropping at breakaway,
joint 2's encoder 4000 counts/rev; every other assumption as :data:`ASSUMPTIONS`."""
FIRST_SET_OUTSIDE = ("fig6a", "payload6a", "fig10a")
"""The entries the first set left outside a factor 3 of the paper's numbers (``--budget sweep``'s sets table)."""
STRIBECK_FIELDS = ("active_static_N_m", "active_coulomb_N_m", "active_stribeck_rad_s")
"""Joint 1's Stribeck friction: the first of the two features added to the first set."""
ENCODER_FIELDS = ("joint2_encoder_counts_per_rev",)
"""Joint 2's finer encoder: the second."""
CHOSEN_FOR_THE_MATCH = STRIBECK_FIELDS + ENCODER_FIELDS
"""The fields of :data:`ASSUMPTIONS` whose values were picked inside the region where every entry lands within 3x
of the paper's numbers (the module doc): informed by those numbers, not predictions of them."""


def _first_with(fields: tuple[str, ...]) -> HardwareAssumptions:
    """The first set with ``fields`` as in :data:`ASSUMPTIONS`."""
    return replace(FIRST_ASSUMPTIONS, **{f: getattr(ASSUMPTIONS, f) for f in fields})


ASSUMPTION_SETS: dict[str, HardwareAssumptions] = {
    "first set": FIRST_ASSUMPTIONS,
    "+ Stribeck friction": _first_with(STRIBECK_FIELDS),
    "+ joint 2's finer encoder": _first_with(ENCODER_FIELDS),
    "both (the main job's)": _first_with(CHOSEN_FOR_THE_MATCH),
}
"""The first set, each of the two added features alone, and both: which feature moves which entry
(``uos reproduce --budget sweep`` runs them)."""

PAPER_FACTS: tuple[PaperFact, ...] = (
    PaperFact("position sensors", "each active joint has an actuator and a position sensor (e.g., an encoder); each "
              "passive joint a holding brake and a position sensor", "Sec. I",
              "encoders on both joints; their resolution is not given: assumed (motor encoder behind the drive on "
              "joint 1, directly on joint 2)"),
    PaperFact("drive", "joint 1: a dc servo motor with a harmonic-drive gear", "Sec. V-A",
              f"ratio not given: assumed {ASSUMPTIONS.harmonic_drive_ratio:g}:1; its dry friction assumed (the "
              f"paper reports none): breakaway {ASSUMPTIONS.active_static_N_m:g} N m falling to "
              f"{ASSUMPTIONS.active_coulomb_N_m:g} N m over a Stribeck velocity of "
              f"{ASSUMPTIONS.active_stribeck_rad_s * 1e3:g} mrad/s"),
    PaperFact("brake", "joint 2: electromagnetic brake; because of the time delay in the brake operation the passive "
              "joints cannot stop at an exact angle", "Sec. V-A, II-C",
              f"delay not given: assumed {ASSUMPTIONS.brake_release_delay_s * 1e3:g} ms; the paths' release is "
              "commanded that nominal delay early (the paper knows the brake is slow)"),
    PaperFact("model parameters", "m1 = 2.0 kg, m2 = 1.0 kg, L = 0.3 m, D1 = 2.2 N m s/rad, J_M = 0.24 kg m^2, "
              "calculated or determined experimentally in advance", "Table I, Sec. V-D", "the same (arai2dof)"),
    PaperFact("passive friction", "'when the friction of the passive joint is negligibly small' (the condition of "
              "eq. (26))", "Sec. IV-B", f"small: {ASSUMPTIONS.passive_coulomb_N_m:g} N m"),
    PaperFact("velocity", "measured values of the joint angle and velocity are substituted in the law; x and x' are "
              "measured values", "Sec. II-B, IV-B", "how velocity was measured is not given: backward differences "
              "of the encoder readings assumed"),
    PaperFact("sampling", "sampling interval 2 ms (16-MHz i80386 + 80387)", "Sec. V-B", "2 ms, as the paper"),
    PaperFact("gains", "the feedback gains are set so that the pole of the system is a triple root (Fig. 6); no "
              "value, and none for the path law", "Sec. V-B, eq. (22)",
              f"triple pole at {ASSUMPTIONS.pole_rad_s:g} rad/s assumed"),
    PaperFact("step error", "the measured value of the active component converges to the reference; 'the error "
              "from the reference after the convergence' is 0.14 / 0.08 mm; with the payload 'the error of the "
              "active components after the step response' x 0.18, y 0.24 mm; one run each", "Sec. V-B, V-D",
              "the error of the encoder-measured active component after convergence (the instant is not given: max "
              "over the last 1 s of the 3 s run; a stuck arm's error is constant there)"),
    PaperFact("path error", "'the maximum deviation is 0.29 mm in Fig. 10(a), and 0.72 mm in Fig. 10(b)'", "Sec. V-E",
              "the largest encoder-measured normal deviation after release, to the path's end"),
    PaperFact("path start", "the passive joint is fixed and the active joint accelerated; path tracking begins when "
              "the brake is released; y0 = 0, y0' = 0.7 m/s", "Sec. V-E",
              f"release commanded the brake's nominal delay ({ASSUMPTIONS.brake_release_anticipation_s * 1e3:g} ms) "
              "before the planned path start, so that the joint comes free there; the tracking law starts when the "
              "brake is free"),
    PaperFact("final passive velocity", "the final velocity of the passive components is generally not zero; in the "
              "experiments the passive joints were forced to stop with the brake (the instant is not given)",
              "Sec. II-C", "steps run with the brake released (joint 2's friction stops it); stopping it with the "
              "brake is measured (`release_and_stop.braked_step`, not in the main job): braked during the "
              "convergence the error of that instant stays, braked while joint 1 hunts it depends on the hunt's "
              "phase at the brake's instant"),
)
"""What the paper states about its arm and its measurements (each with its place), beside what our runs use: the
paper gives no resolution, friction, delay or gain value, so those stay stated assumptions."""

