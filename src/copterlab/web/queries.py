"""The query parameters of the web API's routes, grouped (``copterlab serve``, docs/web.md).

Each group is a FastAPI dependency: an ``async`` function (trivial, so it runs on the event
loop) whose parameters are the route's query parameters, with their names, defaults and
types, and which only collects them. Checks stay in the routes and
:mod:`copterlab.web.service`, in the order they had, so a bad value gets the same error.
A route lists its groups in its old parameter order: FastAPI solves the dependencies in
that order, so the OpenAPI document and a message naming several bad values keep their
order too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from fastapi import Query

from copterlab.web import service as S


@dataclass(frozen=True)
class BuildQuery:
    """The catalog and the build's ids as given (None: the page's default)."""

    catalog: str | None
    rotors: int | None
    battery: int | None
    esc: int | None
    motor: int | None
    propeller: int | None

    def ids(self) -> dict:
        """The build's ids, checked (:func:`copterlab.web.service.build_ids`)."""
        return S.build_ids(self.rotors, self.battery, self.esc, self.motor, self.propeller)


async def build_query(catalog: str | None = None, rotors: int | None = None,
                      battery: int | None = None, esc: int | None = None,
                      motor: int | None = None, propeller: int | None = None) -> BuildQuery:
    return BuildQuery(catalog, rotors, battery, esc, motor, propeller)


async def model_query(mode: str = "default", mass_model: str = "program",
                      propeller_model: str | None = None, fallback: str | None = None,
                      altitude_m: float = 200.0, temperature_c: float = 40.0,
                      bmcf: float = 0.20, other_current_a: float = 1.0) -> S.ModelQuery:
    """The design-model options (``evaluate``, ``build``, ``charts``, ``search``)."""
    return S.ModelQuery(mode=mode, mass_model=mass_model, propeller_model=propeller_model,
                        fallback=fallback, altitude_m=altitude_m,
                        temperature_c=temperature_c, bmcf=bmcf,
                        other_current_a=other_current_a)


async def mission_model_query(mode: str = "default", propeller_model: str | None = None,
                              fallback: str | None = None) -> S.ModelQuery:
    """The design-model options a mission takes (the rest at their defaults)."""
    return S.ModelQuery(mode=mode, propeller_model=propeller_model, fallback=fallback)


@dataclass(frozen=True)
class BandQuery:
    """The uncertainty band of ``evaluate`` and ``build``: on/off and its samples."""

    band: bool | None
    samples: int


async def band_query(band: bool | None = None, samples: int = 256) -> BandQuery:
    return BandQuery(band, samples)


async def payload_query(payload_kg: float = 0.0) -> float:
    """The payload of the results card's hover [kg]."""
    return payload_kg


@dataclass(frozen=True)
class SearchParams:
    """The search's inputs as given (``rotors`` a comma list, ``require`` the repeated
    requirement parameters, ``objective`` the top list's metric)."""

    catalog: str | None
    rotors: str
    require: list[str] | None
    weights: str
    pareto: str
    top: int
    objective: str

    def query(self) -> S.SearchQuery:
        """The search request (rotors parsed: a bad list is an error)."""
        return S.SearchQuery(rotors=S.parse_rotors(self.rotors),
                             requirements=tuple(self.require or ()), weights=self.weights,
                             pareto=self.pareto, top=self.top, top_by=self.objective)


async def search_query(catalog: str | None = None, rotors: str = "3,4,6",
                       require: Annotated[list[str] | None, Query()] = None,
                       weights: str = "4,1,1,4,1,2",
                       pareto: str = "payload_kg:max,cost_usd:min", top: int = 10,
                       objective: str = "best_criterion") -> SearchParams:
    return SearchParams(catalog, rotors, require, weights, pareto, top, objective)


async def mission_query(payload_kg: float = 0.5, distance_m: float = 1000.0,
                        bearing_deg: float = 0.0, wind_m_s: float = 0.0,
                        wind_from_deg: float | None = None, cruise_altitude_m: float = 30.0,
                        vehicles: int = 0) -> S.MissionQuery:
    """The delivery mission (and the Monte-Carlo's vehicle count)."""
    return S.MissionQuery(payload_kg=payload_kg, distance_m=distance_m,
                          bearing_deg=bearing_deg, wind_m_s=wind_m_s,
                          wind_from_deg=wind_from_deg, cruise_altitude_m=cruise_altitude_m,
                          vehicles=vehicles)
