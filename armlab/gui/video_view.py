"""The video area: paints the newest view image scaled to fit (aspect kept, centred, black borders) and turns
mouse positions into image pixels (u right, v down, pixel centres at integers).

``hovered(u, v)`` is emitted while the mouse moves over the image, ``left()`` when it leaves the image and
``clicked(u, v)`` on a left click.
"""

from __future__ import annotations

from PyQt6.QtCore import QPointF, QRectF, QSize, Qt, pyqtSignal
from PyQt6.QtGui import QColor, QImage, QPainter
from PyQt6.QtWidgets import QSizePolicy, QWidget

IMAGE_SIZE = (1280, 720)


def fit_rect(image_w: int, image_h: int, widget_w: float, widget_h: float) -> tuple[float, float, float, float]:
    """(x, y, w, h) of the largest centred rectangle with the image's aspect ratio inside the widget."""
    scale = min(widget_w / image_w, widget_h / image_h)
    w, h = image_w * scale, image_h * scale
    return (widget_w - w) / 2.0, (widget_h - h) / 2.0, w, h


def widget_to_image(x: float, y: float, rect, image_w: int, image_h: int) -> tuple[float, float] | None:
    """Image pixel (u, v) under widget point (x, y), or None outside the image."""
    rx, ry, rw, rh = rect
    u = (x - rx) * image_w / rw - 0.5
    v = (y - ry) * image_h / rh - 0.5
    if -0.5 <= u < image_w - 0.5 and -0.5 <= v < image_h - 0.5:
        return u, v
    return None


def image_to_widget(u: float, v: float, rect, image_w: int, image_h: int) -> tuple[float, float]:
    """Widget point of image pixel (u, v) (inverse of ``widget_to_image``)."""
    rx, ry, rw, rh = rect
    return rx + (u + 0.5) * rw / image_w, ry + (v + 0.5) * rh / image_h


class VideoView(QWidget):
    """Shows QImages; reports the image pixel under the mouse."""

    hovered = pyqtSignal(float, float)
    left = pyqtSignal()
    clicked = pyqtSignal(float, float)

    def __init__(self, parent=None):
        super().__init__(parent)
        self._image: QImage | None = None
        self.setMouseTracking(True)
        self.setMinimumSize(480, 270)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setCursor(Qt.CursorShape.CrossCursor)

    def sizeHint(self) -> QSize:
        return QSize(*IMAGE_SIZE)

    @property
    def image_size(self) -> tuple[int, int]:
        if self._image is None:
            return IMAGE_SIZE
        return self._image.width(), self._image.height()

    def image_rect(self) -> tuple[float, float, float, float]:
        return fit_rect(*self.image_size, self.width(), self.height())

    def set_image(self, image: QImage) -> None:
        self._image = image
        self.update()

    def to_widget(self, u: float, v: float) -> QPointF:
        """Widget point of image pixel (u, v)."""
        return QPointF(*image_to_widget(u, v, self.image_rect(), *self.image_size))

    def pixel_at(self, point: QPointF) -> tuple[float, float] | None:
        return widget_to_image(point.x(), point.y(), self.image_rect(), *self.image_size)

    def paintEvent(self, event) -> None:
        painter = QPainter(self)
        painter.fillRect(self.rect(), QColor(0, 0, 0))
        if self._image is not None:
            painter.drawImage(QRectF(*self.image_rect()), self._image)
        painter.end()

    def mouseMoveEvent(self, event) -> None:
        pixel = self.pixel_at(event.position())
        if pixel is None:
            self.left.emit()
        else:
            self.hovered.emit(*pixel)

    def leaveEvent(self, event) -> None:
        self.left.emit()

    def mousePressEvent(self, event) -> None:
        pixel = self.pixel_at(event.position())
        if event.button() == Qt.MouseButton.LeftButton and pixel is not None:
            self.clicked.emit(*pixel)
