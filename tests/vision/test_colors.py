"""The colour table: loading with validation, saving, classification on simulated frames under lighting changes."""

import json

import numpy as np
import pytest

from armlab.errors import BadFileError
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.objects import COLOR_BGR, COLORS, SimObject, default_dims
from armlab.vision.blocks import DetectionConfig, detect_blocks
from armlab.vision.calibration import calibrate
from armlab.vision.colors import (
    COLOR_NAMES,
    DEFAULT_COLORS_PATH,
    OTHER,
    colors_to_dict,
    default_colors,
    load_colors,
    save_colors,
)


def test_the_shipped_table_holds_the_six_colours_in_both_spaces():
    table = load_colors()
    assert table.names == COLOR_NAMES == tuple(COLORS)
    assert table.space == "HSV"
    assert all(c.hsv and c.ycrcb for c in table.classes)
    assert load_colors(DEFAULT_COLORS_PATH) == default_colors()


def test_save_and_load_round_trip(tmp_path):
    table = default_colors().with_space("YCrCb").with_range("red", 0, (10, 160, 90), (250, 250, 140))
    path = tmp_path / "colors.json"
    save_colors(path, table)
    assert load_colors(path) == table
    assert load_colors(path).get("red").ycrcb[0] == ((10, 160, 90), (250, 250, 140))


def _write(tmp_path, mutate):
    doc = colors_to_dict(default_colors())
    mutate(doc)
    path = tmp_path / "colors.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.update(format="armlab-board"), "format"),
    (lambda d: d.update(space="RGB"), "space"),
    (lambda d: d["colors"].pop("orange"), "colors"),
    (lambda d: d["colors"]["red"]["HSV"].__setitem__(0, [[10, 0, 0], [5, 255, 255]]), "lower ≤ upper"),
    (lambda d: d["colors"]["blue"]["HSV"].__setitem__(0, [[100, 0, 0], [200, 255, 255]]), "179"),
    (lambda d: d["colors"]["green"].update(bgr=[1, 2]), "bgr"),
    (lambda d: d["colors"]["green"].update(HSV=[]), "no HSV range"),
    (lambda d: d["colors"]["purple"].pop("YCrCb"), "YCrCb"),
])
def test_an_invalid_file_is_reported_by_name_and_left_untouched(tmp_path, mutate, message):
    path = _write(tmp_path, mutate)
    before = path.read_text()
    with pytest.raises(BadFileError, match=message) as error:
        load_colors(path)
    assert str(path) in str(error.value)
    assert path.read_text() == before


def test_missing_and_unparsable_files(tmp_path):
    with pytest.raises(BadFileError, match="does not exist"):
        load_colors(tmp_path / "none.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(BadFileError, match="bad.json"):
        load_colors(tmp_path / "bad.json")


def test_masks_and_labels_agree_and_colours_outside_the_six_are_other():
    """The six block colours are their classes; grey (the board), black, white, cyan and pink are none."""
    table = default_colors()
    pixels = np.array([COLOR_BGR[c] for c in COLORS], np.uint8)
    converted = table.convert(pixels)
    assert [table.names[i] for i in table.labels(converted)] == list(COLORS)
    for i, name in enumerate(COLORS):
        assert table.mask(converted, name)[i] == 255
    for bgr in ((128, 128, 128), (20, 20, 20), (240, 240, 240), (230, 200, 40), (180, 120, 235)):
        assert table.classify(np.full((50, 3), bgr, np.uint8))[0] == OTHER, bgr


@pytest.mark.parametrize("space", ["HSV", pytest.param("YCrCb", marks=pytest.mark.xfail(strict=True, reason=(
    "known limitation: the shipped YCrCb table's red and purple ranges overlap at low brightness (Y < 40), so a "
    "dark red face reads purple; the HSV table, the default, tells them apart")))])
def test_every_colour_is_read_right_under_changing_light(space, tag_detector):
    """Two large and a small block of each colour, three lighting seeds and two camera poses."""
    rows = (("large", 200.0), ("small", 330.0), ("large", 420.0))
    objects = [SimObject(6 * k + i + 1, "cube", color, size, -275.0 + 110.0 * i, y, 0.0, 0.2 * k,
                         default_dims("cube", size))
               for i, color in enumerate(COLORS) for k, (size, y) in enumerate(rows)]
    config = DetectionConfig(colors=default_colors().with_space(space))
    for camera, seed in ((None, 1), (21, 2), (21, 3)):
        frame, _ = simulated_frame(objects, camera_seed=camera, seed=seed)
        detections = detect_blocks(frame, calibrate(frame, detector=tag_detector), config)
        found = {(round((b.x + 275.0) / 110.0), b.size): b.color for b in detections.blocks}
        expected = {(round((o.x + 275.0) / 110.0), o.size): o.color for o in objects}
        assert len(detections.blocks) == len(objects)
        assert found == expected
