"""The catalog's numpy core (:class:`copterlab.catalog.table.ComponentTable`): what the design
path reads instead of the DataFrames (issue 11 item 5). The core must hold the same
numbers in the same order as the DataFrame, say where each row came from, and find rows by
id the way ``DataFrame.loc`` / ``Index.get_indexer`` did."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

from copterlab.catalog import TABLES, Catalog, load_catalog
from copterlab.catalog.table import ComponentTable


def test_core_holds_the_frame_s_numbers_and_where_each_row_came_from():
    catalog = load_catalog()
    for name in TABLES:
        core = catalog.core(name)
        frame = catalog.table(name)
        np.testing.assert_array_equal(core.ids, frame.index.to_numpy())
        assert core.columns == tuple(frame.columns)
        for column in frame.columns:
            if pd.api.types.is_numeric_dtype(frame[column].dtype):
                assert core[column].dtype == frame[column].dtype
                np.testing.assert_array_equal(core.floats(column),
                                              frame[column].to_numpy(dtype=float))
    motors = catalog.core("motors")
    # motors.csv: the header on line 1, motor id k on line k + 1 (no blank lines)
    assert motors.origin(0) == "motors.csv, line 2"
    assert motors.origin(36) == "motors.csv, line 38" and motors.ids[36] == 37
    with pytest.raises(ValueError):
        motors["kv_rpm_per_v"][0] = 1.0  # read-only: the core is shared


def test_loading_builds_no_dataframe_until_one_is_asked_for():
    catalog = load_catalog()
    core = catalog.core("escs")
    assert core._frame == []  # nothing built by loading, counting or the arrays
    assert catalog.counts["escs"] == 38 and catalog.arrays().escs.id.size == 38
    assert core._frame == []
    frame = catalog.escs
    assert catalog.escs is frame  # built once, then the same object


def test_positions_and_select_find_rows_by_id_like_pandas():
    ids = np.array([7, 3, 12, 3, 5])
    core = ComponentTable("motors", ids, {"x": np.arange(5.0)}, {"x": "numeric"})
    frame = pd.DataFrame({"x": np.arange(5.0)}, index=pd.Index(ids, name="id"))
    wanted = np.array([[5, 12], [99, 7]])
    # the first row of a repeated id (pandas refuses get_indexer on a repeated index)
    np.testing.assert_array_equal(core.positions(wanted), [[4, 2], [-1, 0]])
    np.testing.assert_array_equal(core.positions([3]), [1])
    first = frame[~frame.index.duplicated()]  # unique ids: exactly pandas' get_indexer
    np.testing.assert_array_equal(
        ComponentTable("motors", first.index.to_numpy(), {}, {}).positions([5, 12, 7, 4]),
        first.index.get_indexer([5, 12, 7, 4]))
    np.testing.assert_array_equal(core.select([12, 7]).floats("x"), [2.0, 0.0])
    with pytest.raises(KeyError, match="99"):
        core.select([7, 99])
    # sorted: ascending id, equal ids in table order (stable), as sort_index(kind="stable")
    np.testing.assert_array_equal(core.sorted().floats("x"),
                                  frame.sort_index(kind="stable")["x"].to_numpy())
    empty = ComponentTable("motors", np.array([], np.int64), {}, {})
    np.testing.assert_array_equal(empty.positions([1, 2]), [-1, -1])


def test_a_catalog_of_dataframes_keeps_them_and_gets_its_core_from_them():
    thesis = load_catalog()
    batteries = thesis.batteries.iloc[::-1]  # descending ids: a catalog need not be sorted
    cat = Catalog(thesis.propellers, thesis.motors, thesis.escs, batteries, "mine")
    assert cat.batteries is batteries
    core = cat.core("batteries")
    np.testing.assert_array_equal(core.ids, batteries.index.to_numpy())
    np.testing.assert_array_equal(core.sorted().ids, np.arange(1, 37))
    np.testing.assert_array_equal(cat.arrays().batteries.capacity_mah,
                                  thesis.arrays().batteries.capacity_mah)
    # dataclasses.replace and with_tables: the other tables are kept as they were
    replaced = dataclasses.replace(cat, batteries=thesis.batteries.loc[[32]])
    assert replaced.counts["batteries"] == 1 and replaced.source == "mine"
    light = thesis.with_tables("one battery", batteries=thesis.core("batteries").select([32]))
    assert light.counts == {"propellers": 43, "motors": 50, "escs": 38, "batteries": 1}
    assert light.core("motors") is thesis.core("motors")
    assert light.batteries.loc[32, "capacity_mah"] == thesis.batteries.loc[32, "capacity_mah"]
    with pytest.raises(KeyError):
        thesis.with_tables("x", wheels=None)
