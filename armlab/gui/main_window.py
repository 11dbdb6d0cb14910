"""The station's main window: layout and wiring only.

Video with its view buttons in the middle, readouts and direct-control sliders on the left, the e-stop and the
command buttons on the right, the status line, plots and log below the video. Buttons start state-machine
routines or queue arm commands and return at once; the camera thread delivers frames; timers on the GUI thread
tick the state machine (100 Hz) and refresh the readouts (20 Hz). Nothing here waits on hardware.
"""

from __future__ import annotations

import datetime as dt
import logging
from pathlib import Path

from PyQt6.QtCore import QBuffer, QObject, Qt, QTimer, pyqtSignal
from PyQt6.QtGui import QKeySequence, QShortcut
from PyQt6.QtWidgets import (
    QButtonGroup,
    QComboBox,
    QFileDialog,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QMainWindow,
    QMessageBox,
    QPushButton,
    QRadioButton,
    QScrollArea,
    QSpinBox,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from armlab.errors import ArmLabError
from armlab.files import write_bytes_atomic, write_json_atomic
from armlab.gui import readouts
from armlab.gui.commands import DirectControl, Watch
from armlab.gui.detection import DetectionLoop
from armlab.gui.event_panel import EventPanel
from armlab.gui.frame_worker import RECORDING_RATES, CameraThread, FrameResult, FrameWorker
from armlab.gui.log_panel import LogPanel
from armlab.gui.panels import ReadoutPanel, SliderPanel
from armlab.gui.plots import History, PlotPanel
from armlab.gui.video_view import VideoView
from armlab.gui.views import VIEWS
from armlab.hardware.frame_folder import save_frame
from armlab.hardware.recording import DEFAULT_MAX_FPS
from armlab.planning.motion import SETTLED
from armlab.station.statemachine import Outcome, State, display_name
from armlab.tasks import click, teach
from armlab.tasks.basic import calibrate_camera, go_to_sleep, initialize
from armlab.tasks.events import EVENTS

log = logging.getLogger("armlab.station")

EVENT_BUTTONS = (
    ("Pick 'n sort", "pick_n_sort"),
    ("Pick 'n stack", "pick_n_stack"),
    ("Line 'em up", "line_em_up"),
    ("Stack 'em high", "stack_em_high"),
    ("To the sky", "to_the_sky"),
    ("Sort 'n stack", "sort_n_stack"),
)
"""(button caption, event name) of each competition event."""
LEVELS = (1, 2, 3)
TICK_MS = 10
READOUT_MS = 50
PLOT_EVERY = 5
"""Readout ticks between plot redraws (4 Hz)."""
ESTOP_STYLE = ("QPushButton { background: #c62828; color: white; font-size: 20px; font-weight: bold; "
               "min-height: 90px; border-radius: 8px; } QPushButton:pressed { background: #8e0000; }")
CHECKED_STYLE = ("QPushButton:checked { background: #1565c0; color: white; font-weight: bold; "
                 "border: 2px solid #0d2c6b; border-radius: 4px; padding: 4px 8px; }")
"""How every armed toggle (a checked button) looks: white bold text on strong blue, unlike any idle button."""


MAX_SIZE = (1750, 1048)
"""The window's largest first size (px); it fits a 1280×800 screen, the Events group in view."""
TITLE_BAR_PX = 32
"""Room left on the screen for the window's title bar."""


def default_size(available_width: int, available_height: int) -> tuple[int, int]:
    """The window's first size (px) on a screen with that much room: all of it, at most ``MAX_SIZE``."""
    return min(available_width, MAX_SIZE[0]), min(available_height - TITLE_BAR_PX, MAX_SIZE[1])


def _stamp() -> str:
    return dt.datetime.now().strftime("%Y%m%d-%H%M%S-%f")[:-3]


class _StatusBridge(QObject):
    """Carries the state machine's (state, status) to the GUI thread, whichever thread changed them."""

    changed = pyqtSignal(str, str)


class MainWindow(QMainWindow):
    """The control station for one ``Station``; ``start_note`` (how it was started) goes to the status line,
    ``seed`` (the simulated layout's, None when unknown) into the events' result documents."""

    def __init__(self, station, start_note: str = "", seed: int | None = None):
        super().__init__()
        station.clock.leave()  # the GUI thread drives the simulation from its timer: it must not hold time back
        self.station = station
        self.machine = station.machine
        self.watch = Watch()
        self.direct = DirectControl(station.control)
        self.history = History()
        self.result: FrameResult | None = None
        self.mouse: tuple[float, float] | None = None
        self.hover_frame = -1  # number of the camera frame the hover readout shows
        self.click_mode: str | None = None
        self.frames_shown = 0
        self.teacher = teach.Teacher()
        self.tuner = None
        self._announce_after: int | None = None
        self._ticks = 0
        self._closed = False
        self.confirm = self._ask
        """Asks a yes-or-no question (text) and returns the answer: a message box (tests answer it themselves)."""
        self.event_files: tuple[Path, Path] | None = None
        """The result document and the window picture of the last event run, once saved."""
        self.seed = seed
        self.setWindowTitle("ArmLab Station — SIMULATION" if station.simulated else "ArmLab Station")
        available = self.screen().availableGeometry()
        self.resize(*default_size(available.width(), available.height()))
        self.setStyleSheet(CHECKED_STYLE)

        self.detection = DetectionLoop(station.camera, station.perception)
        self.worker = FrameWorker(station.camera, lambda: self.detection.latest, lambda: station.calibration)
        self.camera_thread = CameraThread(self.worker)

        self._build()
        self._bridge = _StatusBridge()
        self._bridge.changed.connect(self._on_status)
        bridge = self._bridge
        self.machine.subscribe(lambda state, status: bridge.changed.emit(state, status))
        self.worker.frame_ready.connect(self._on_frame)
        self.worker.message.connect(self.say)
        self.worker.recording_progress.connect(self._on_recording_progress)
        for key in (Qt.Key.Key_Space, Qt.Key.Key_Escape):
            shortcut = QShortcut(QKeySequence(key), self)
            shortcut.setContext(Qt.ShortcutContext.WindowShortcut)
            shortcut.activated.connect(self.emergency_stop)

        self.tick_timer = QTimer(self)
        self.tick_timer.timeout.connect(self._tick)
        self.readout_timer = QTimer(self)
        self.readout_timer.timeout.connect(self._refresh_readouts)
        self.detection.start()
        self.camera_thread.start()
        self.tick_timer.start(TICK_MS)
        self.readout_timer.start(READOUT_MS)

        self._on_status(self.machine.state, self.machine.status)
        note = start_note or ("Running on the simulated workcell" if station.simulated else "Running on hardware")
        self.say(f"{note}; {station.start_note}")

    # --- layout ----------------------------------------------------------------------------------------------

    def _build(self) -> None:
        self.buttons: dict[str, QPushButton] = {}
        central = QWidget()
        row = QHBoxLayout(central)
        left = QVBoxLayout()
        self.readouts = ReadoutPanel()
        self.sliders = SliderPanel()
        self.sliders.toggled.connect(self._direct_control)
        self.sliders.moved.connect(self._slider_moved)
        left.addWidget(self.readouts)
        left.addWidget(self.sliders)
        left.addStretch(1)
        row.addLayout(left, 0)
        row.addLayout(self._build_centre(), 1)
        right = self._build_buttons()
        right.setMinimumWidth(250)
        right.setMaximumWidth(290)
        row.addWidget(right, 0)
        self.setCentralWidget(central)
        self.view_buttons[VIEWS[0]].setChecked(True)

    def _build_centre(self) -> QVBoxLayout:
        centre = QVBoxLayout()
        views = QHBoxLayout()
        views.addWidget(QLabel("View:"))
        self.view_group = QButtonGroup(self)
        self.view_buttons: dict[str, QRadioButton] = {}
        for name in VIEWS:
            button = QRadioButton(name)
            self.view_group.addButton(button)
            self.view_buttons[name] = button
            views.addWidget(button)
            button.toggled.connect(lambda on, n=name: on and self.set_view(n))
        views.addStretch(1)
        centre.addLayout(views)
        self.video = VideoView()
        self.video.hovered.connect(self._on_hover)
        self.video.left.connect(self._on_leave)
        self.video.clicked.connect(self._on_click)
        centre.addWidget(self.video, 1)
        hover = QHBoxLayout()
        self.pixel_label, self.world_label = QLabel(), QLabel()
        for caption, label in (("Mouse (u, v, d):", self.pixel_label), ("World (x, y, z):", self.world_label)):
            hover.addWidget(QLabel(caption))
            label.setMinimumWidth(220)
            hover.addWidget(label)
        hover.addStretch(1)
        centre.addLayout(hover)
        status = QHBoxLayout()
        self.state_label = QLabel()
        self.state_label.setStyleSheet("font-weight: bold")
        self.status_label = QLabel()
        self.status_label.setWordWrap(True)
        self.status_label.setStyleSheet("font-size: 14px")
        status.addWidget(self.state_label)
        status.addWidget(self.status_label, 1)
        centre.addLayout(status)
        self.event_panel = EventPanel(self.station, self.seed)
        self.event_panel.start_clicked.connect(self.start_event)
        self.event_panel.finished.connect(self._event_finished)
        centre.addWidget(self.event_panel)
        self.tabs = QTabWidget()
        self.plots = PlotPanel(self.history)
        plots_page = QWidget()
        plots_layout = QVBoxLayout(plots_page)
        plots_layout.setContentsMargins(0, 0, 0, 0)
        plots_layout.addWidget(self.plots)
        plots_layout.addWidget(self._button("Export plots (PNG + CSV)", self.export_plots))
        self.log_panel = LogPanel(logging.getLogger("armlab"))
        self.tabs.addTab(self.log_panel, "Log")
        self.tabs.addTab(plots_page, "Plots")
        self.tabs.setMaximumHeight(240)
        self.tabs.currentChanged.connect(lambda index: index == 1 and self.plots.refresh())
        centre.addWidget(self.tabs)
        self._clear_hover()
        return centre

    def _button(self, caption: str, slot, checkable: bool = False) -> QPushButton:
        button = QPushButton(caption)
        button.setCheckable(checkable)
        button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        if checkable:
            button.toggled.connect(slot)
        else:
            button.clicked.connect(lambda: slot())
        self.buttons[caption] = button
        return button

    def _group(self, title: str, *rows) -> QGroupBox:
        """A group box holding ``rows``, each a widget across the box or a pair of widgets side by side."""
        box = QGroupBox(title)
        layout = QGridLayout(box)
        for i, row in enumerate(rows):
            if isinstance(row, tuple):
                for j, widget in enumerate(row):
                    layout.addWidget(widget, i, j)
            else:
                layout.addWidget(row, i, 0, 1, 2)
        return box

    def _build_buttons(self) -> QWidget:
        """The right column: the e-stop and the Events always in view, the other groups between them in a
        scroll area (at 1280×800 and more they fit without scrolling)."""
        column = QWidget()
        column_layout = QVBoxLayout(column)
        column_layout.setContentsMargins(0, 0, 0, 0)
        panel = QWidget()
        layout = QVBoxLayout(panel)
        layout.setContentsMargins(0, 0, 0, 0)
        estop = self._button("EMERGENCY STOP", lambda: self.emergency_stop())
        estop.setStyleSheet(ESTOP_STYLE)
        estop.setToolTip("Torque off on every servo now (also Space or Esc)")
        column_layout.addWidget(estop)
        layout.addWidget(self._group(
            "Arm",
            (self._button("Initialize", self.initialize_arm), self._button("Sleep", self.sleep_arm)),
            (self._button("Torque off", self.torque_off), self._button("Torque on", self.torque_on)),
            (self._button("Open gripper", lambda: self.gripper(True)),
             self._button("Close gripper", lambda: self.gripper(False))),
        ))
        layout.addWidget(self._group(
            "Camera",
            (self._button("Calibrate", self.calibrate),
             self._button("Detect blocks", self.detect_blocks, checkable=True)),
            (self._button("Colour tuner", self.open_color_tuner), self._button("Save frame", self.save_frame)),
            self._button("Record camera session", self.record_session, checkable=True),
            self._recording_controls(),
            self._button("Calibration report", self.calibration_report),
        ))
        self.repeat_count = QSpinBox()
        self.repeat_count.setRange(1, 100)
        self.repeat_count.setPrefix("× ")
        repeat = QWidget()
        repeat_row = QHBoxLayout(repeat)
        repeat_row.setContentsMargins(0, 0, 0, 0)
        repeat_row.addWidget(self._button("Repeat", self.repeat_waypoints))
        repeat_row.addWidget(self.repeat_count)
        layout.addWidget(self._group(
            "Teach and repeat",
            (self._button("Record waypoint", self.record_waypoint),
             self._button("Clear waypoints", self.clear_waypoints)),
            repeat,
            (self._button("Save waypoints", lambda: self.save_waypoints()),
             self._button("Load waypoints", lambda: self.load_waypoints())),
        ))
        layout.addWidget(self._group(
            "Click on the video",
            (self._button("Click to grab", lambda on: self.set_click_mode("grab", on), checkable=True),
             self._button("Click to place", lambda on: self.set_click_mode("place", on), checkable=True)),
        ))
        events = self.events_group = QGroupBox("Events")
        grid = QGridLayout(events)
        self.level = QComboBox()
        self.level.addItems([f"Level {n}" for n in LEVELS])
        self.level.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        grid.addWidget(self.level, 0, 0, 1, 2)
        for i, (caption, name) in enumerate(EVENT_BUTTONS):
            grid.addWidget(self._button(caption, lambda n=name: self.start_event(n)), 1 + i // 2, i % 2)
        layout.addStretch(1)
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setFrameShape(QScrollArea.Shape.NoFrame)
        scroll.setWidget(panel)
        column_layout.addWidget(scroll, 1)
        column_layout.addWidget(events)
        return column

    # --- status ----------------------------------------------------------------------------------------------

    def say(self, text: str) -> None:
        """Show ``text`` in the status line (and the log)."""
        self.machine.say(text)

    def _on_status(self, state: str, status: str) -> None:
        if self._closed:
            return
        self.state_label.setText(f"[{state.replace('_', ' ')}]")
        self.status_label.setText(status)
        log.info("[%s] %s", state, status)
        if state != State.MANUAL and self.sliders.enable.isChecked():
            self.sliders.enable.blockSignals(True)
            self.sliders.enable.setChecked(False)
            self.sliders.enable.blockSignals(False)
            self.sliders.set_sliders_enabled(False)
        if state == State.ESTOP:
            self._end_click_mode()
        panel = self.event_panel
        if panel.running and state != panel.name and self.machine.outcome is not None:
            panel.end(self.machine.outcome)

    def _start(self, state: str, routine, status: str, title: str = "") -> bool:
        """Start ``routine`` in ``state`` (shown as ``title``); one running already goes on unless the user
        agrees to abandon it."""
        title = title or display_name(state)
        if self.machine.busy and not self._may_abandon(title):
            started = False
        else:
            started = self.machine.start(state, routine, status, title)
        if not started and routine is not None:
            routine.close()
        return started

    def _may_abandon(self, title: str) -> bool:
        """Ask whether the running routine may be abandoned for ``title``; an event abandoned ends its run."""
        running = self.machine.title
        if not self.confirm(f'Abandon "{running}" and start "{title}"?'):
            self.say(f"{running} goes on")
            return False
        if self.event_panel.running:
            self.event_panel.end(Outcome(self.machine.state, f"abandoned for {title}", stopped=True))
        return True

    def _ask(self, question: str) -> bool:
        no = QMessageBox.StandardButton.No
        return QMessageBox.question(self, "Abandon the routine?", question, defaultButton=no) != no

    def _run_routine(self, state: str, make_routine, status: str, *args, title: str = "") -> bool:
        """Start ``make_routine(station, *args)`` in ``state`` (shown as ``title``), or say why it cannot run;
        True when it started."""
        try:
            routine = make_routine(self.station, *args)
        except ArmLabError as error:
            self.say(str(error))
            return False
        return self._start(state, routine, status, title)

    # --- timers ----------------------------------------------------------------------------------------------

    def _tick(self) -> None:
        self.machine.tick()
        message = self.direct.poll()
        for text in ([message] if message else []) + self.watch.poll():
            self.say(text)

    def _refresh_readouts(self) -> None:
        state = self.station.arm.state
        self.readouts.show_state(state, self.station.arm.gripper_status)
        if state is not None and not self.sliders.enable.isChecked():
            self.sliders.set_joints(state.positions)  # off, the sliders show the arm; on, they lead it
        if state is not None:
            self.history.add(state.timestamp, state.positions, readouts.tip_pose(state.positions)[:3])
        self._ticks += 1
        if self._ticks % PLOT_EVERY == 0 and self.tabs.currentIndex() == 1:
            self.plots.refresh()

    # --- video -----------------------------------------------------------------------------------------------

    def set_view(self, name: str) -> None:
        self.worker.view = name
        self.detection.want_tags = name == "Tags"
        self.detection.want_blocks = name == "Blocks" or self.buttons["Detect blocks"].isChecked()
        if not self.view_buttons[name].isChecked():
            self.view_buttons[name].setChecked(True)

    def _on_frame(self, result: FrameResult) -> None:
        if self._closed:
            return
        self.result = result
        self.video.set_image(result.image)
        self.frames_shown += 1
        if self.mouse is not None:
            self._show_hover()
        found = result.overlays
        if self._announce_after is not None and (found.blocks_frame > self._announce_after or found.error):
            self._announce_after = None
            self.say(found.error if found.blocks is None else self._blocks_summary(found.blocks, result))

    def _blocks_summary(self, detections, result: FrameResult) -> str:
        """What detection found, and whether the arm in ``result``'s frame hides part of the board."""
        config = self.station.perception.config
        hidden = readouts.arm_hidden_share(result.frame, result.calibration, config.board, config.arm_margin_mm)
        return readouts.blocks_summary(detections, hidden)

    def _on_hover(self, u: float, v: float) -> None:
        self.mouse = (u, v)
        self._show_hover()

    def _on_leave(self) -> None:
        self.mouse = None
        self._clear_hover()

    def _show_hover(self) -> None:
        reading = None
        if self.result is not None:
            reading = readouts.hover_reading(self.result.view, self.mouse, self.result.frame, self.result.calibration)
        if reading is None:
            self._clear_hover()
            return
        self.pixel_label.setText(reading.pixel_text)
        self.world_label.setText(reading.world_text)
        self.hover_frame = self.result.frame.frame_number

    def _clear_hover(self) -> None:
        self.pixel_label.setText(f"({readouts.DASH}, {readouts.DASH}, {readouts.DASH})")
        self.world_label.setText(f"({readouts.DASH}, {readouts.DASH}, {readouts.DASH})")

    def _on_click(self, u: float, v: float) -> None:
        if self.click_mode is None or self.result is None:
            return
        reading = readouts.hover_reading(self.result.view, (u, v), self.result.frame, self.result.calibration)
        if reading is None or reading.world is None:
            self.say("No world point there (no depth or no calibration): click on the board or a block")
            return
        mode = self.click_mode
        self._end_click_mode()
        x, y, z = reading.world
        routine = click.click_grab if mode == "grab" else click.click_place
        state = State.CLICK_GRAB if mode == "grab" else State.CLICK_PLACE
        self._run_routine(state, routine, f"Click to {mode} at ({x:+.0f}, {y:+.0f}, {z:+.0f}) mm…", (x, y),
                          title=f"Click to {mode}")

    def set_click_mode(self, mode: str, on: bool) -> None:
        other = "Click to place" if mode == "grab" else "Click to grab"
        if on:
            self.click_mode = mode
            self.buttons[other].setChecked(False)
            self.say(f"Click to {mode}: click on the video where the arm should {mode}")
        elif self.click_mode == mode:
            self.click_mode = None

    def _end_click_mode(self) -> None:
        self.click_mode = None
        for caption in ("Click to grab", "Click to place"):
            self.buttons[caption].blockSignals(True)
            self.buttons[caption].setChecked(False)
            self.buttons[caption].blockSignals(False)

    # --- arm buttons -----------------------------------------------------------------------------------------

    def emergency_stop(self) -> None:
        """Torque off on every servo at once, drop every routine and queued command. Returns at once: the bus work
        is the arm's own threads' (the broadcast, then each servo's confirmation), and the status line follows
        the confirmations as they arrive."""
        self.machine.estop(wait=False)
        self.direct = DirectControl(self.station.control)

    def initialize_arm(self) -> None:
        self._start(State.INITIALIZE, initialize(self.station), "Initialising: torque on, opening the gripper, "
                    "going home…")

    def sleep_arm(self) -> None:
        self._start(State.SLEEP, go_to_sleep(self.station), "Going to the sleep pose…")

    def torque_off(self) -> None:
        self.machine.stop("Torque off requested")
        command = self.station.control.submit("torque off", self.station.arm.torque_off)
        self.watch.add("Torque off", command, lambda _: "Torque off — the arm is limp: support it before moving "
                       "it by hand")

    def torque_on(self) -> None:
        if self.machine.state == State.ESTOP:
            self.say("E-stop is on: press Initialize to turn the torque on again")
            return
        command = self.station.control.torque(True)
        self.watch.add("Torque on", command, lambda _: "Torque on — the arm holds where it is")

    def gripper(self, open_it: bool) -> None:
        control = self.station.control
        command = control.gripper_open() if open_it else control.gripper_close()
        what = "Opening the gripper" if open_it else "Closing the gripper"
        arm = self.station.arm
        self.watch.add(what, command, lambda _: readouts.gripper_done_text(arm.gripper_status),
                       settled=lambda: arm.gripper_status in SETTLED)
        self.say(f"{what}…")
        self.teacher.gripper = "open" if open_it else "closed"

    def _direct_control(self, on: bool) -> None:
        if on:
            state = self.station.arm.state
            if state is None:
                self.say("No joint state from the arm yet: check that it is connected and powered")
            if state is None or not self._start(State.MANUAL, None, "Manual — move the joints with the sliders"):
                self.sliders.enable.setChecked(False)
                return
            self.sliders.set_joints(state.positions)
            self.sliders.set_sliders_enabled(True)
        else:
            self.sliders.set_sliders_enabled(False)
            if self.machine.state == State.MANUAL:
                self.machine.stop("Direct control off — idle")

    def _slider_moved(self) -> None:
        if self.machine.state == State.MANUAL:
            self.direct.request(self.sliders.joint_targets(), self.sliders.moving_time_s, self.sliders.accel_time_s)

    # --- camera buttons --------------------------------------------------------------------------------------

    def calibrate(self) -> None:
        self._start(State.CALIBRATE, calibrate_camera(self.station), "Calibrating…")

    def detect_blocks(self, on: bool) -> None:
        self.detection.want_blocks = on or self.worker.view == "Blocks"
        self._announce_after = None
        if on:
            self._announce_after = self.detection.latest.blocks_frame
            self.set_view("Blocks")
            self.say("Detecting blocks…")

    def open_color_tuner(self) -> None:
        from armlab.gui.color_tuner import open_tuner

        self.tuner = open_tuner(self, self.station)
        self.tuner.saved.connect(lambda _: self.say("Colour table saved; block detection uses it from now on"))

    def _latest_frame(self):
        frame = self.station.camera.latest()
        if frame is None:
            self.say("No camera frame yet — check the camera")
        return frame

    def save_frame(self) -> None:
        frame = self._latest_frame()
        if frame is None:
            return
        folder = self.station.data_dir / "frames" / _stamp()
        job = self.station.run_job(save_frame, frame, folder)
        self.watch.add("Saving the frame", job, lambda path: f"Frame saved to {path}")

    def _recording_controls(self) -> QWidget:
        """The frames per second a camera-session recording keeps, and below it the recording's progress."""
        self.recording_rate = QComboBox()
        for caption, max_fps in RECORDING_RATES:
            self.recording_rate.addItem(caption, max_fps)
        self.recording_rate.setCurrentIndex(self.recording_rate.findData(DEFAULT_MAX_FPS))
        self.recording_rate.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.recording_rate.setToolTip("Frames a camera-session recording keeps per second; fewer make smaller files")
        self.recording_label = QLabel()
        self.recording_label.setWordWrap(True)
        self.recording_label.hide()
        self.recording_path = ""
        controls = QWidget()
        layout = QVBoxLayout(controls)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.recording_rate)
        layout.addWidget(self.recording_label)
        return controls

    def record_session(self, on: bool) -> None:
        self.recording_rate.setEnabled(not on)
        if on:
            folder = self.station.data_dir / "recordings"
            folder.mkdir(parents=True, exist_ok=True)
            self.recording_path = str(folder / f"session-{_stamp()}.db3")
            self.worker.start_recording(self.recording_path, self.recording_rate.currentData())
        else:
            self.worker.stop_recording()

    def _on_recording_progress(self, path: str, text: str) -> None:
        """Show the size and free space of the recording last started; "" means it ended (by the button or by
        itself). News of an earlier recording is left out."""
        if self._closed or path != self.recording_path:
            return
        self.recording_label.setText(text)
        self.recording_label.setVisible(bool(text))
        if not text:
            button = self.buttons["Record camera session"]
            button.blockSignals(True)
            button.setChecked(False)
            button.blockSignals(False)
            self.recording_rate.setEnabled(True)

    def calibration_report(self) -> None:
        cal = self.station.calibration
        if cal is None:
            self.say("No calibration yet: press Calibrate first")
            return
        frame = self._latest_frame()
        if frame is None:
            return
        from armlab.vision.calibration_report import write_report

        folder = self.station.data_dir / "reports" / _stamp()
        job = self.station.run_job(write_report, folder, frame, cal, self.station.board, {cal.method: cal})
        self.watch.add("The calibration report", job, lambda doc: (
            f"Calibration report written to {folder}: grid RMS {doc['grid_validation']['rms_mm']:.2f} mm, "
            f"{doc['grid_validation']['rms_px']:.2f} px"))

    # --- teach and repeat, events ----------------------------------------------------------------------------

    def _teach(self, action) -> None:
        """Run ``action(teacher)`` and show the message it returns, or what went wrong."""
        try:
            self.say(action(self.teacher))
        except ArmLabError as error:
            self.say(str(error))

    def record_waypoint(self) -> None:
        def record(teacher):
            waypoint = teacher.record(self.station)
            return f"Waypoint {len(teacher.waypoints)} recorded (gripper {waypoint.gripper})"

        self._teach(record)

    def clear_waypoints(self) -> None:
        self._teach(lambda teacher: teacher.clear() or "Waypoints cleared")

    def repeat_waypoints(self) -> None:
        cycles, moving_time, accel_time = (self.repeat_count.value(), self.sliders.moving_time_s,
                                           self.sliders.accel_time_s)
        waypoints = list(self.teacher.waypoints)
        self._run_routine(State.REPEAT, teach.repeat, f"Repeating {len(waypoints)} waypoints {cycles} time(s), "
                          f"{moving_time:.1f} s each…", waypoints, cycles, moving_time, accel_time)

    def save_waypoints(self, path=None) -> None:
        path = path or self._ask_path(QFileDialog.getSaveFileName, "Save waypoints")
        if path:
            self._teach(lambda teacher: teacher.save(path) or f"{len(teacher.waypoints)} waypoints saved to {path}")

    def load_waypoints(self, path=None) -> None:
        path = path or self._ask_path(QFileDialog.getOpenFileName, "Load waypoints")
        if path:
            self._teach(lambda teacher: teacher.load(path) or f"{len(teacher.waypoints)} waypoints loaded from "
                        f"{path}")

    def _ask_path(self, dialog, title: str) -> str:
        path, _ = dialog(self, title, str(self.station.data_dir / "waypoints.json"), "Waypoints (*.json)")
        return path

    def start_event(self, name: str) -> None:
        event, level = EVENTS[name], LEVELS[self.level.currentIndex()]
        if level not in event.levels:
            levels = ", ".join(str(n) for n in event.levels)
            self.say(f"{event.title} has level {levels} only; choose another level")
            return
        status = f"{event.title} level {level} (time limit {event.time_limit_s:.0f} s)…"
        if self._run_routine(name, event.routine, status, level, title=event.title):
            self.event_panel.begin(name, level)

    def picture(self) -> bytes:
        """The window as it looks now, as PNG bytes."""
        picture = QBuffer()
        picture.open(QBuffer.OpenModeFlag.WriteOnly)
        self.grab().save(picture, "PNG")
        return bytes(picture.data())

    def prepare_event(self, name: str, level: int) -> None:
        """Choose ``level`` and show event ``name`` in the event panel, ready to start."""
        self.level.setCurrentIndex(LEVELS.index(level))
        self.event_panel.prepare(name, level)

    def _event_finished(self, document: dict, summary: str) -> None:
        """Save an ended event's result document and a picture of the window showing its result, once the
        panel's new text is laid out, as ``<data>/events/<stamp>-<event>-L<level>.json`` and ``.png``."""
        stem = self.station.data_dir / "events" / f"{_stamp()}-{document['event']}-L{document['level']}"
        paths = (stem.with_suffix(".json"), stem.with_suffix(".png"))
        QTimer.singleShot(0, lambda: self._save_event(document, summary, paths))

    def _save_event(self, document: dict, summary: str, paths: tuple[Path, Path]) -> None:
        if self._closed:
            return
        try:
            write_json_atomic(paths[0], document)
            write_bytes_atomic(paths[1], self.picture())
        except (OSError, ArmLabError) as error:
            self.say(f"{summary}; saving the result failed: {error}")
            return
        self.event_files = paths
        self.say(f"{summary}; saved {paths[0]} and {paths[1]}")

    def export_plots(self) -> None:
        try:
            paths = self.plots.export(self.station.data_dir / "plots", _stamp())
        except OSError as error:
            self.say(f"Exporting the plots failed: {error}")
            return
        self.say("Plots exported: " + ", ".join(str(p) for p in paths))

    # --- closing ---------------------------------------------------------------------------------------------

    def shutdown(self) -> None:
        """Stop the timers and the camera and detection threads (the station itself is closed by its owner)."""
        if self._closed:
            return
        self._closed = True
        self.tick_timer.stop()
        self.readout_timer.stop()
        self.event_panel.stop()
        self.camera_thread.stop()
        self.detection.stop()
        self.log_panel.detach()

    def closeEvent(self, event) -> None:
        self.shutdown()
        super().closeEvent(event)
