"""The colour tuner: its model masks and re-detects as bounds change; the widget works offscreen and saves."""

import numpy as np
import pytest

from armlab.gui.color_tuner import ColorTuner
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.render import LABEL_OBJECT
from armlab.hardware.sim.scenes import make_scene
from armlab.vision.apriltags import TagDetector
from armlab.vision.calibration import calibrate
from armlab.vision.color_tuning import ColorTuningModel
from armlab.vision.colors import default_colors, load_colors


@pytest.fixture(scope="module")
def scene():
    """Pick 'n sort level 2 (six blocks), its calibration and ground truth."""
    objects = make_scene("pick_n_sort", 2, seed=4)
    frame, result = simulated_frame(objects, camera_seed=21)
    return frame, calibrate(frame, detector=TagDetector()), result


def _pixels_of(result, color):
    ids = [o.id for o in result.objects if o.color == color]
    return np.isin(result.labels, [LABEL_OBJECT + i for i in ids])


def test_the_mask_covers_the_blocks_of_its_colour_and_not_the_board(scene):
    frame, cal, result = scene
    model = ColorTuningModel(default_colors(), frame, cal)
    color = result.objects[0].color
    mask = model.mask(color) > 0
    blocks = _pixels_of(result, color)
    assert mask[blocks].mean() > 0.8
    assert mask[~blocks].mean() < 0.01
    assert len(model.detections().blocks) == len(result.objects)


def test_narrowing_a_range_loses_its_blocks_and_switching_space_keeps_working(scene):
    frame, cal, result = scene
    model = ColorTuningModel(default_colors(), frame, cal)
    color = result.objects[0].color
    lower, upper = model.bounds(color)
    model.set_bounds(color, 0, lower, (lower[0], upper[1], upper[2]))
    for extra in range(1, model.range_count(color)):
        low, _ = model.bounds(color, extra)
        model.set_bounds(color, extra, low, (low[0], 255, 255))
    assert model.mask(color)[_pixels_of(result, color)].mean() < 0.2
    with pytest.raises(ValueError):
        model.set_bounds(color, 0, (10, 0, 0), (5, 255, 255))
    model.set_space("YCrCb")
    assert model.mask(color)[_pixels_of(result, color)].mean() > 0.8
    found = {(b.color, b.size) for b in model.detections().blocks}
    assert found == {(o.color, o.size) for o in result.objects}


def test_the_widget_tunes_shows_and_saves(qtbot, scene, tmp_path):
    frame, cal, result = scene
    path = tmp_path / "colors.json"
    tuner = ColorTuner(default_colors(), path)
    qtbot.addWidget(tuner)
    tuner.set_frame(frame, cal)
    tuner.resize(900, 700)
    tuner.show()
    color = result.objects[0].color
    tuner.color.setCurrentText(color)
    assert "blocks" in tuner.status.text()
    _, lower, upper = tuner.sliders[1]
    lower.setValue(200)
    assert tuner.model.bounds(color)[0][1] == 200, "the S (or Cr) lower bound follows its slider"
    tuner.space.setCurrentText("YCrCb")
    assert [label.text() for label, _, _ in tuner.sliders] == ["Y", "Cr", "Cb"]
    assert upper.maximum() == 255
    with qtbot.waitSignal(tuner.saved):
        tuner.save_button.click()
    saved = load_colors(path)
    assert saved.space == "YCrCb" and saved.get(color).hsv[0][0][1] == 200
    assert tuner.grab().save(str(tmp_path / "tuner.png"))


def test_the_sliders_show_their_numbers_units_and_what_a_range_is(qtbot, scene, tmp_path):
    frame, cal, _ = scene
    tuner = ColorTuner(default_colors(), tmp_path / "colors.json")
    qtbot.addWidget(tuner)
    tuner.set_frame(frame, cal)
    tuner.color.setCurrentText("red")
    assert tuner.range_index.text() == "1 of 2", "red's two ranges, counted from 1"
    lower, upper = tuner.model.bounds("red", 0)
    assert [(low.text(), high.text()) for low, high in tuner.values] == [(str(a), str(b))
                                                                        for a, b in zip(lower, upper, strict=True)]
    assert "0–179" in tuner.units[0].text() and "0–255" in tuner.units[1].text()
    tuner.range_index.setValue(2)
    assert tuner.values[0][0].text() == str(tuner.model.bounds("red", 1)[0][0])
    _, low_slider, _ = tuner.sliders[2]
    low_slider.setValue(90)
    assert tuner.values[2][0].text() == "90" and tuner.model.bounds("red", 1)[0][2] == 90
    assert "range" in tuner.range_index.toolTip() and "range" in tuner.range_help.text()
    tuner.space.setCurrentText("YCrCb")
    assert tuner.units[0].text().startswith("luma")
    assert tuner.range_index.text().endswith(f" of {tuner.model.range_count('red')}")
    assert tuner.grab().save(str(tmp_path / "tuner.png"))
