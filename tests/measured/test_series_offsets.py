"""Propeller series offsets of the fitted static model (issue 10, item 1 target).

Reference: the UIUC static data (shared/data/measured/uiuc_static_propellers.csv), its
``Family`` codes mapped to series by ``physics.constants.UIUC_FAMILY_SERIES``. The
acceptance test is the issue's "Done when": leave-one-propeller-out C_T and C_M median
error <= 8 % and 90th percentile <= 20 %, on the 235 propellers of plausible geometry (the
set the model is fitted on); the figures of docs/measured-data.md are checked to ±1 point
(medians) / ±1.5 points (p90). The honesty of the LOPO is checked by hand and by
corrupting a held-out propeller's own data.
"""

import math
from dataclasses import fields

import numpy as np
import pandas as pd
import pytest

from copterlab.catalog import Catalog, load_catalog
from copterlab.design.options import DesignOptions
from copterlab.measured.measured_propeller import (
    design_coefficients,
    fitted_propeller,
    has_series_offset,
)
from copterlab.measured.propeller_fit import (
    UIUC_LOPO_ERRORS,
    UIUC_SERIES_OFFSETS,
    coefficient_error,
    fit_series_offsets,
    fit_static_model,
    leave_one_out_errors,
    point_trend_factors,
    restrict,
    series_known,
    uiuc_series,
)
from copterlab.measured.uiuc import read_uiuc
from copterlab.physics import propeller as prop
from copterlab.physics.constants import (
    PROPELLER_SERIES,
    UIUC_FAMILY_SERIES,
    PropellerSeriesOffsets,
)


@pytest.fixture(scope="module")
def uiuc(shared_data_dir):
    return read_uiuc(shared_data_dir / "measured" / "uiuc_static_propellers.csv")


@pytest.fixture(scope="module")
def lopo(uiuc):
    return {m: leave_one_out_errors(uiuc, m) for m in ("fitted", "fitted-series")}


def test_vocabulary_covers_every_uiuc_family(uiuc):
    assert set(uiuc.propellers["family"]) <= set(UIUC_FAMILY_SERIES)
    assert set(UIUC_FAMILY_SERIES.values()) <= set(PROPELLER_SERIES)
    assert len(set(UIUC_FAMILY_SERIES.values())) == len(UIUC_FAMILY_SERIES)  # one-to-one


def test_refit_reproduces_the_shipped_offsets(uiuc):
    got = fit_series_offsets(uiuc)
    shipped = PropellerSeriesOffsets()
    assert UIUC_SERIES_OFFSETS == shipped
    assert got.series == shipped.series and got.propellers == shipped.propellers
    for name in ("thrust_log_offset", "torque_log_offset"):
        assert np.allclose(getattr(got, name), getattr(shipped, name), rtol=1e-6, atol=1e-8)
    # series of one propeller have none: they are the pooled model
    counts = uiuc_series(uiuc)[~uiuc.propellers["doubtful"]].value_counts()
    assert set(shipped.series) == set(counts.index[counts >= 2])
    # the APC lines the market catalog uses: slow flyers far above the pooled model
    off = shipped.as_dict()
    assert math.exp(off["apc-sf"]["thrust_log_offset"]) == pytest.approx(1.298, abs=0.005)
    assert abs(off["apc-e"]["thrust_log_offset"]) < 0.06


def test_offset_is_the_mean_residual_of_the_series(uiuc):
    # closed form: offset = mean over the series' propellers of ln(measured / pooled)
    c = fit_static_model(uiuc).constants
    props = uiuc.propellers[~uiuc.propellers["doubtful"]]
    sf = props[props["family"] == "apcsf"]
    # the measured C_T divided by the speed trend's factor, averaged per propeller (C_T0)
    pts = uiuc.points
    c0 = pts["thrust_coeff"].to_numpy() / point_trend_factors(pts, c)[0]
    mean = pd.Series(c0, index=pts["propeller"]).groupby(level=0).mean().loc[sf.index]
    pooled = prop.fitted_thrust_coefficient(sf["diameter_m"], sf["pitch_m"], sf["blades"], c)
    expected = float(np.mean(np.log(mean.to_numpy() / np.asarray(pooled))))
    assert PropellerSeriesOffsets().as_dict()["apc-sf"]["thrust_log_offset"] == pytest.approx(
        expected, rel=1e-6)


def test_leave_one_out_with_series_meets_the_issue_target(lopo, uiuc):
    # the acceptance test of issue 10, item 1 (plausible geometry, the fitted set)
    s = lopo["fitted-series"].summary(doubtful=False)
    assert s["propellers"] == 235
    for q in ("thrust", "torque"):
        assert s[q]["median"] <= 0.08, q
        assert s[q]["p90"] <= 0.20, q
    # the figures of docs/measured-data.md
    assert s["thrust"]["median"] == pytest.approx(0.066, abs=0.01)
    assert s["thrust"]["p90"] == pytest.approx(0.177, abs=0.015)
    assert s["torque"]["median"] == pytest.approx(0.069, abs=0.01)
    assert s["torque"]["p90"] == pytest.approx(0.171, abs=0.015)
    # all 239 (the four of doubtful geometry included): C_M p90 just above 20 %
    a = lopo["fitted-series"].summary()
    assert a["thrust"]["median"] <= 0.08 and a["torque"]["median"] <= 0.08
    assert a["thrust"]["p90"] == pytest.approx(0.187, abs=0.015)
    assert a["torque"]["p90"] == pytest.approx(0.202, abs=0.015)
    # much better than the pooled model, on the same propellers
    p = lopo["fitted"].summary(doubtful=False)
    for q in ("thrust", "torque"):
        assert s[q]["median"] < p[q]["median"] - 0.02
        assert s[q]["p90"] < p[q]["p90"] - 0.08
    # series known: the 230 plausible propellers whose series has an offset
    known = restrict(lopo["fitted-series"], series_known(uiuc), "known").summary(False)
    assert known["propellers"] == 230
    assert known["torque"]["p90"] <= 0.20 and known["thrust"]["p90"] <= 0.20


def test_leave_one_out_keeps_the_held_out_propeller_out_of_its_offset(uiuc, lopo):
    props = uiuc.propellers
    plausible = props.index[~props["doubtful"]]
    e = lopo["fitted-series"].propellers
    sf = plausible[props.loc[plausible, "family"] == "apcsf"]
    for pid in (sf[0], plausible[0]):
        train = plausible[plausible != pid]
        c = fit_static_model(uiuc, propeller_ids=train).constants
        o = fit_series_offsets(uiuc, c, train)
        row = props.loc[pid]
        series = UIUC_FAMILY_SERIES[row.family]
        pts = uiuc.points[uiuc.points["propeller"] == pid]
        ct = (prop.fitted_thrust_coefficient(row.diameter_m, row.pitch_m, row.blades, c,
                                             series, o) * point_trend_factors(pts, c)[0]).mean()
        assert e.loc[pid, "model_thrust_coeff"] == pytest.approx(ct, rel=1e-12)
    # corrupting a held-out propeller's own measurements leaves its prediction unchanged
    pid = sf[0]
    pts = uiuc.points.copy()
    sel = pts["propeller"] == pid
    pts.loc[sel, ["thrust_coeff", "torque_coeff"]] *= 3.0
    bent = leave_one_out_errors(type(uiuc)(uiuc.source, pts, uiuc.propellers), "fitted-series")
    assert bent.propellers.loc[pid, "model_thrust_coeff"] == pytest.approx(
        e.loc[pid, "model_thrust_coeff"], rel=1e-12)
    assert bent.propellers.loc[pid, "model_torque_coeff"] == pytest.approx(
        e.loc[pid, "model_torque_coeff"], rel=1e-12)
    # ... while it does move the other slow flyers' predictions (through their offset)
    other = sf[1]
    assert bent.propellers.loc[other, "model_thrust_coeff"] > 1.05 * e.loc[
        other, "model_thrust_coeff"]


def test_a_series_of_two_is_predicted_pooled_when_one_is_held_out(uiuc, lopo):
    # zin has two propellers: with one held out, one is left, fewer than the minimum 2,
    # so the held-out one is predicted by the pooled model
    props = uiuc.propellers
    zin = props.index[props["family"] == "zin"]
    assert len(zin) == 2
    for pid in zin:
        assert lopo["fitted-series"].propellers.loc[pid, "model_thrust_coeff"] == pytest.approx(
            lopo["fitted"].propellers.loc[pid, "model_thrust_coeff"], rel=1e-12)


def test_shipped_error_distribution_of_the_series_model(uiuc, lopo):
    known = restrict(lopo["fitted-series"], series_known(uiuc), "known")
    got, shipped = coefficient_error(known), UIUC_LOPO_ERRORS["fitted-series"]
    for f in fields(shipped):
        assert getattr(got, f.name) == pytest.approx(getattr(shipped, f.name), rel=1e-3,
                                                     abs=1e-5), f.name
    # narrower than the pooled model's: the bands of a known series are tighter
    pooled = UIUC_LOPO_ERRORS["fitted"]
    assert shipped.thrust_log_sd < 0.75 * pooled.thrust_log_sd
    assert shipped.torque_log_sd < 0.75 * pooled.torque_log_sd


def test_log_offsets_of_missing_and_unknown_series():
    o = PropellerSeriesOffsets()
    t, m = o.log_offsets(["apc-e", None, float("nan"), "", "no-such-series"])
    i = o.series.index("apc-e")
    assert t[0] == o.thrust_log_offset[i] and m[0] == o.torque_log_offset[i]
    assert np.all(t[1:] == 0.0) and np.all(m[1:] == 0.0)
    assert o.log_offsets("uiuc-vp") == (0.0, 0.0)  # one propeller in the data: none


def test_catalog_propeller_with_series_gets_the_offset():
    thesis = load_catalog()
    table = thesis.propellers.iloc[:4].copy()
    table["series"] = ["apc-sf", "", "no-such-series", np.nan]
    cat = Catalog(propellers=table, motors=thesis.motors, escs=thesis.escs,
                  batteries=thesis.batteries, source="thesis + series")
    packed = design_coefficients(cat, DesignOptions())
    pooled = design_coefficients(thesis, DesignOptions(), list(table.index))
    assert list(packed.source) == ["fitted-series", "fitted", "fitted", "fitted"]
    o = PropellerSeriesOffsets().as_dict()["apc-sf"]
    assert packed.thrust_coeff[0, 0] == pytest.approx(
        pooled.thrust_coeff[0, 0] * math.exp(o["thrust_log_offset"]), rel=1e-12)
    assert packed.torque_coeff[0, 0] == pytest.approx(
        pooled.torque_coeff[0, 0] * math.exp(o["torque_log_offset"]), rel=1e-12)
    assert np.array_equal(packed.thrust_coeff[1:], pooled.thrust_coeff[1:])
    assert np.array_equal(packed.torque_coeff[1:], pooled.torque_coeff[1:])
    # thesis mode (the formula) ignores the series
    thesis_options = DesignOptions(mode="thesis")
    assert np.array_equal(design_coefficients(cat, thesis_options).thrust_coeff,
                          design_coefficients(thesis, thesis_options,
                                              list(table.index)).thrust_coeff)


def test_fitted_propeller_source_and_values():
    d, h = 10 * 0.0254, 4.7 * 0.0254
    with_series = fitted_propeller(d, h, 2, series="apc-sf")
    without = fitted_propeller(d, h, 2)
    assert with_series.source == "fitted-series" and without.source == "fitted"
    assert with_series.thrust_coeff / without.thrust_coeff == pytest.approx(
        math.exp(PropellerSeriesOffsets().as_dict()["apc-sf"]["thrust_log_offset"]))
    assert fitted_propeller(d, h, 2, series="uiuc-vp").source == "fitted"
    assert has_series_offset("apc-e") and not has_series_offset(None)


def test_market_apc_propellers_carry_their_series():
    market = load_catalog("market")
    p = market.propellers
    names = p["name"].astype(str)
    e = names.str.fullmatch(r"APC [\d.]+x[\d.]+E")
    assert e.sum() == 90 and (p.loc[e, "series"] == "apc-e").all()
    sf = names.str.fullmatch(r"APC [\d.]+x[\d.]+SF")
    assert sf.sum() == 28 and (p.loc[sf, "series"] == "apc-sf").all()
    mr = names.str.fullmatch(r"APC [\d.]+x[\d.]+MR")
    assert mr.sum() == 14 and p.loc[mr, "series"].isna().all()
    assert p.loc[~names.str.startswith("APC"), "series"].isna().all()
    packed = design_coefficients(market, DesignOptions(), list(p.index[e][:3]))
    assert set(packed.source) == {"fitted-series"}
    assert pd.Series(p["series"].dropna()).isin(PropellerSeriesOffsets().series).all()


def test_bench_uses_the_series(tmp_path):
    from copterlab.design.bench import setup_from_catalog

    market = load_catalog("market")
    p = market.propellers
    sf = int(p.index[p["series"] == "apc-sf"][0])
    motor = int(market.motors.index[0])
    setup = setup_from_catalog(market, motor, sf, directory=tmp_path)
    packed = design_coefficients(market, DesignOptions(), [sf])
    assert setup.propeller.source == "fitted-series"
    assert setup.propeller.thrust_coeff == pytest.approx(packed.thrust_coeff[0, 0], rel=1e-12)
    assert setup.propeller.torque_coeff == pytest.approx(packed.torque_coeff[0, 0], rel=1e-12)


def test_held_out_uiuc_propellers_of_known_series_fall_in_their_band(shared_data_dir):
    # the band of a propeller with a known series uses the with-series LOPO distribution
    from copterlab.design.uncertainty import pessimistic_factors

    data = read_uiuc(shared_data_dir / "measured" / "uiuc_static_propellers.csv")
    e = restrict(leave_one_out_errors(data, "fitted-series"), series_known(data), "k")
    e = e.propellers[~e.propellers["doubtful"]]
    err = UIUC_LOPO_ERRORS["fitted-series"]
    low, high = err.quantile_factors(0.1), err.quantile_factors(0.9)
    for i, name in enumerate(("thrust", "torque")):
        ratio = e[f"{name}_coeff"] / e[f"model_{name}_coeff"]
        inside = ((ratio >= low[i]) & (ratio <= high[i])).mean()
        assert 0.72 < inside < 0.88, name  # a p10-p90 band holds ≈ 80 %
    # and a market propeller of a known series gets the narrower band
    market = load_catalog("market")
    p = market.propellers
    e_id = int(p.index[p["series"] == "apc-e"][0])
    packed = design_coefficients(market, DesignOptions(), [e_id])
    assert packed.source[0] == "fitted-series"
    assert pessimistic_factors("fitted-series")[0] > pessimistic_factors("fitted")[0]
    assert pessimistic_factors("fitted-series")[1] < pessimistic_factors("fitted")[1]
