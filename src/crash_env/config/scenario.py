"""Collision scenario, time integration and the TCSS settings (docs/model.md sections 8-10)."""

from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from .base import Finite, NonNegative, Positive, Section, field

__all__ = ["Scenario", "Integration", "TCSSSettings"]


class Scenario(Section):
    impact_speed: Positive = field("m/s", "speed of the moving trainset at first contact")
    initial_gap: NonNegative = field("m", "gap between the two heading couplers' faces at t = 0")
    carbody_raise: Finite = field(
        "m", "initial vertical raise of every carbody of the moving trainset over its bogies (held by the "
        "suspension; whatever scenario.attitude says): the vertical offset between the trainsets (EN 15227 "
        "scenario 1: 0.04)")
    carbody_pitch: Finite = field(
        "rad", "initial pitch of the moving trainset (about the global y axis; positive lowers the carbody end "
        "facing the direction of travel); which carbodies take it: scenario.attitude", ge=-0.05, le=0.05)
    carbody_yaw: Finite = field(
        "rad", "initial yaw of the moving trainset (about the vertical; positive turns the end facing the "
        "direction of travel to the left); which carbodies take it: scenario.attitude", ge=-0.05, le=0.05)
    attitude: Literal["lead", "carbody", "trainset"] = field(
        "", "reading of carbody_pitch and carbody_yaw. lead (default): the lead carbody alone turns about its "
        "own CG, the attitude the colliding end meets, one kink of the A1-A2 joint (its rear end-plane distance "
        "x angle); carbody: every moving carbody turns about its own CG (kinks every joint "
        "by the sum of the two end distances x angle, 25 mm per mrad on the paper trains); trainset: the whole "
        "trainset turns as one rigid body about the lead carbody's CG (no kinks; a following carbody is raised "
        "by pitch x distance and shifted by yaw x distance from that CG, 77.5 mm per mrad at A4 of the paper trains, "
        "beyond its stops from 1 mrad)",
        default="lead",
    )
    end_time: Positive = field("s", "latest simulated time")


class Integration(Section):
    method: Literal["zhai", "zhai_pc"] = field("", "Zhai two-step explicit, or with trapezoidal velocity corrector")
    time_step: Positive = field("s", "integration step")
    psi: Finite = field("-", "Zhai's psi", ge=0.5, le=1.0)
    phi: Finite = field("-", "Zhai's phi", ge=0.5, le=1.0)
    output_rate: Positive = field("Hz", "rate of the stored histories")
    fidelity: Literal["paper", "fast"] = field(
        "", "paper: the whole model; fast: rigid track and a time step from the remaining stiffest element",
        default="paper",
    )
    fast_step_fraction: Positive = field(
        "-", "fidelity fast: its step as a fraction of the stable step of the stiffest elastic element present "
        "(rounded down to a whole divisor of tcss.acceleration_window); integration.time_step is then only checked "
        "against the stable step", default=0.6, le=1.0)
    early_stop: bool = field("", "end the run once the collision is over (no energy absorbed and no wheel lifting further for quiet_time)", default=True)
    quiet_time: Positive = field("s", "time without further energy absorption or wheel lift that ends the collision", default=0.1)
    longitudinal_only: bool = field(
        "", "freeze every DOF but the longitudinal ones at their static values, on a rigid track (reference checks)",
        default=False
    )

    @model_validator(mode="after")
    def _phi_not_above_psi(self) -> "Integration":
        if self.phi > self.psi:
            raise ValueError(
                f"phi = {self.phi} must not exceed psi = {self.psi}: phi > psi shrinks the stable step "
                "(docs/references.md 1.3)"
            )
        return self


class TCSSSettings(Section):
    wheel_lift_limit_fraction: Positive = field(
        "-", "val_s of wheel lift as a fraction of the wheel profile's flange height (EN 15227: 0.75)", le=1.0
    )
    crush_limit: Positive = field("m", "val_s of car-end crush (EN 15227 survival space: 0.050)")
    acceleration_limit: Positive = field("m/s^2", "val_s of the 30 ms maximum average acceleration (5 g)")
    acceleration_window: Positive = field("s", "averaging window of the acceleration indicator")
    vehicles: Literal["both", "moving"] = field(
        "", "trainsets whose vehicles are summed into TCSS: both (default) or the moving trainset only. The paper "
        "sums 'the VSS of the individual vehicles in a trainset'; both is the reading kept because the two "
        "trainsets are identical units of the same design in one collision (EN 15227 scenario 1), and because it "
        "keeps the score independent of which trainset carries an initial offset: a raise or pitch of the moving "
        "trainset can damage the standing one (it is the one overridden), which 'moving' would not count",
        default="both",
    )
    crush_reading: Literal["per_vehicle", "approach"] = field(
        "", "car-end crush indicator of a vehicle: per_vehicle (default): its own end's deformation (two ends in "
        "contact are in series and carry the same force; ends of the same type and law each take half the pair's "
        "approach); approach: the pair's whole approach for both vehicles (as a model that lumps both ends into "
        "one crush zone reads it: one crush counted twice)",
        default="per_vehicle",
    )


class Verdicts(Section):
    """The EN 15227 pass / fail criteria that a run is judged by besides its TCSS (docs/model-notes.md,
    "Verdicts"). A failed verdict is a failure status: the run has no TCSS."""

    derailment_lift_fraction: Positive = field(
        "-", "wheel lift, as a fraction of the flange height, above which a wheel has left the rail: the run ends "
        "with status derailed (EN 15227: at least one wheelset of each bogie stays on the track)", default=1.0,
        le=2.0)
    override_motion_limit: Positive = field(
        "m", "largest change of the vertical offset of two ends while they press on each other (override: "
        "49 CFR 238.707(a), 4 in = 0.102 m of underframe elevation difference)", default=0.1016)
    survival_space_limit: Positive = field(
        "m", "largest crush of a vehicle's end past its crush zone (EN 15227: at most 50 mm length reduction of "
        "the survival space)", default=0.05)
    deceleration_limit: Positive = field(
        "m/s^2", "largest mean deceleration of a vehicle over the collision pulse (EN 15227: 5 g); reported as a "
        "verdict, already charged in the TCSS through the 30 ms acceleration", default=5.0 * 9.80665)
