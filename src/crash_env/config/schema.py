"""The root of the parameter schema: one frozen object per configuration file."""

from __future__ import annotations

from pydantic import ValidationError, model_validator
from pydantic_core import InitErrorDetails, PydanticCustomError

from .base import Section, did_you_mean, field
from .devices import CarEnds, Devices
from .scenario import Integration, Scenario, TCSSSettings, Verdicts
from .track import Track
from .uncertainty import UncertainField, range_errors
from .vehicle import BogieType, CarType, Suspension, Trainsets
from .wheel_rail import WheelRail

__all__ = ["Config"]


def _did_you_mean(name: str, options) -> str:
    return did_you_mean(name, options, f"; known: {', '.join(sorted(options))}")


class Config(Section):
    """The whole parameter set of one collision scenario (SI units throughout)."""

    name: str = field("", "label of the scenario")
    car_types: dict[str, CarType]
    bogie_types: dict[str, BogieType]
    suspension: Suspension
    trainsets: Trainsets
    track: Track
    wheel_rail: WheelRail
    devices: Devices
    car_ends: CarEnds
    scenario: Scenario
    integration: Integration
    tcss: TCSSSettings
    verdicts: Verdicts = field("", "pass / fail criteria besides the TCSS", default=Verdicts())
    uncertainty: dict[str, UncertainField] = field(
        "", "ranges of the uncertain inputs, by short name (config.uncertainty); sets no value of the model",
        default={})

    @model_validator(mode="after")
    def _references_exist(self) -> "Config":
        problems = []
        for tname, ctype in self.car_types.items():
            for slot in ("front_bogie", "rear_bogie"):
                ref = getattr(ctype, slot)
                if ref not in self.bogie_types:
                    problems.append(
                        f"car_types.{tname}.{slot} = {ref!r}: no such bogie type"
                        + _did_you_mean(ref, self.bogie_types)
                    )
        for side in ("moving", "standing"):
            for i, car in enumerate(getattr(self.trainsets, side).cars):
                if car.type not in self.car_types:
                    problems.append(
                        f"trainsets.{side}.cars.{i}.type = {car.type!r}: no such car type"
                        + _did_you_mean(car.type, self.car_types)
                    )
        sec = self.suspension.secondary
        for tname, ctype in self.car_types.items():
            for slot in ("front_bogie", "rear_bogie"):
                if slot == "rear_bogie" and ctype.rear_bogie == ctype.front_bogie:
                    continue  # same bogie type: the same check, reported once
                bogie = self.bogie_types.get(getattr(ctype, slot))
                if bogie is None:
                    continue
                frame_cg = bogie.wheel_radius + self.suspension.primary.frame_lever
                seat_gap = (ctype.carbody_cg_height - sec.carbody_lever) - (frame_cg + sec.frame_lever)
                if seat_gap < 0:
                    problems.append(
                        f"car_types.{tname}.carbody_cg_height = {ctype.carbody_cg_height}: the secondary "
                        f"spring's carbody seat lies {-seat_gap:.3f} m below its frame seat (rule: "
                        "carbody_cg_height - h_cb >= wheel_radius + h_bgp + h_bgs)"
                    )
        if self.scenario.impact_speed > self.track.max_impact_speed:
            problems.append(
                f"scenario.impact_speed = {self.scenario.impact_speed:g}: must be <= track.max_impact_speed = "
                f"{self.track.max_impact_speed:g} [m/s] (the track section is sized for it; raise "
                "track.max_impact_speed too)"
            )
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @model_validator(mode="after")
    def _uncertainty_ranges(self) -> "Config":
        """One error per problem of the ``uncertainty`` section, each at its own key."""
        errors = range_errors(self)
        if errors:
            raise ValidationError.from_exception_data("Config", [
                InitErrorDetails(type=PydanticCustomError("uncertainty_range", "{rule}", {"rule": e.rule}),
                                 loc=e.loc, input=e.value) for e in errors])
        return self

    # ---- derived quantities (computed here, never stored as defaults) -------------------------

    def cars(self, side: str):
        """Car placements of one trainset ('moving' or 'standing'), colliding end first."""
        return getattr(self.trainsets, side).cars

    def all_cars(self):
        """(side, index, placement, CarType) for every car, moving trainset first."""
        out = []
        for side in ("moving", "standing"):
            for i, car in enumerate(self.cars(side)):
                out.append((side, i, car, self.car_types[car.type]))
        return out

    def car_mass(self, type_name: str) -> float:
        """Total mass of one car (carbody, two frames, four wheelsets) [kg]."""
        ct = self.car_types[type_name]
        m = ct.carbody.mass
        for slot in (ct.front_bogie, ct.rear_bogie):
            b = self.bogie_types[slot]
            m += b.frame.mass + 2 * b.wheelset.mass
        return m

    def trainset_mass(self, side: str) -> float:
        """Total mass of one trainset [kg]."""
        return sum(self.car_mass(c.type) for c in self.cars(side))
