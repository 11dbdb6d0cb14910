"""The station's perception: a colour table saved through it is written to the data folder, used by the planner
and the live view, and loaded at the next start; a bad saved table is reported, left as it is, and the shipped
one used."""

from dataclasses import replace

from armlab.gui.detection import DetectionLoop
from armlab.hardware.sim.scenes import make_scene
from armlab.planning.planner import Planner, PlannerParts
from armlab.station.perception import COLORS_FILE
from armlab.station.station import build_simulated_station
from armlab.tasks.session import start_up
from armlab.vision.colors import ColorTable, default_colors, load_colors

NOWHERE = ((0, 0, 0), (0, 0, 0))
"""A range no block's pixel falls in (pure black)."""


def without(table: ColorTable, name: str) -> ColorTable:
    """``table`` with colour ``name`` holding no pixel in either space: its blocks are not blocks."""
    return replace(table, classes=tuple(replace(c, hsv=(NOWHERE,), ycrcb=(NOWHERE,)) if c.name == name else c
                                        for c in table.classes))


def looked(station):
    """The blocks' colours a fresh planner's look sees."""
    planner = Planner(PlannerParts.of(station))
    station.machine.run("look", planner.look(), timeout=120.0)
    return sorted(b.color for b in planner.scene.blocks)


def test_a_saved_colour_table_is_used_by_the_planner_and_the_live_view_and_loaded_at_the_next_start(tmp_path):
    station = build_simulated_station(tmp_path, scene=make_scene("pick_n_sort", 1, 0))
    try:
        assert station.perception.colors == default_colors() and "shipped colour table" in station.start_note
        station.machine.run("initialize", start_up(station), timeout=600.0)
        shipped = looked(station)
        assert len(shipped) >= 2, shipped
        gone = shipped[0]
        table = without(default_colors(), gone)
        station.perception.set_colors(table, save=True)
        assert load_colors(tmp_path / COLORS_FILE) == table
        assert looked(station) == [c for c in shipped if c != gone]
        loop = DetectionLoop(station.camera, station.perception)
        loop.want_blocks = True
        found = loop.detect_now(station.camera.latest())
        assert found.colors is table and found.error == ""
        assert sorted(b.color for b in found.blocks.blocks) == [c for c in shipped if c != gone]
    finally:
        station.close()
    again = build_simulated_station(tmp_path)
    try:
        assert again.perception.colors == table
        assert f"colour table {tmp_path / COLORS_FILE} loaded" in again.start_note
    finally:
        again.close()


def test_a_corrupt_saved_colour_table_is_reported_and_the_shipped_one_used(tmp_path, caplog):
    path = tmp_path / COLORS_FILE
    path.write_text('{"format": "armlab-colors", "version": 2,')
    station = build_simulated_station(tmp_path)
    try:
        assert station.perception.colors == default_colors()
        note = station.start_note
        assert str(path) in note and note.endswith("; using the shipped colour table")
        assert station.perception.colors_note in caplog.text
    finally:
        station.close()
    assert path.read_text() == '{"format": "armlab-colors", "version": 2,'
