"""The station's saved calibration at start-up: a file that is not a calibration record is reported, left as it
is, and the station starts uncalibrated."""

from armlab.station.station import CALIBRATION_FILE, build_simulated_station


def test_a_saved_calibration_that_is_not_a_record_leaves_the_station_uncalibrated(tmp_path, caplog):
    path = tmp_path / CALIBRATION_FILE
    path.write_text("[]")
    station = build_simulated_station(tmp_path)
    try:
        assert station.calibration is None
        note = station.calibration_note
        assert note.startswith("not calibrated: ") and str(path) in note and "object" in note
        assert note in caplog.text
    finally:
        station.close()
    assert path.read_bytes() == b"[]"
