"""A SpaceNavigator on a fake USB bus for the tests of the real pyspacemouse/easyhid driver:
only the HID device (enumeration and its raw reports) is faked, where no hardware exists. A
module of its own (like `x_display.py`); the `hid` fixture in conftest.py installs it."""

from __future__ import annotations

import struct

FULL = 350  # the SpaceNavigator's axis_scale: raw counts at full deflection


def report(channel: int, a: int = 0, b: int = 0, c: int = 0) -> bytearray:
    """A raw HID report: channel 1 translation (x, y, z), 2 rotation, 3 buttons (bitmask)."""
    if channel == 3:
        return bytearray([3, a, 0, 0, 0, 0, 0])
    return bytearray(struct.pack("<Bhhh", channel, a, b, c))


class FakeHID:
    """A SpaceNavigator on the USB bus: the reports it has sent, read one per call."""

    vendor_id, product_id = 0x46D, 0xC626
    product_string, manufacturer_string = "SpaceNavigator", "3Dconnexion"
    release_number, serial_number, path = 1, "", b"/dev/hidraw-fake"

    def __init__(self) -> None:
        self.reports: list[bytearray] = []
        self.opened = False

    def open(self) -> None:
        self.opened = True

    def close(self) -> None:
        self.opened = False

    def set_nonblocking(self, nonblocking: bool) -> None:
        assert nonblocking  # a blocking read would stall the control loop

    def read(self, size: int = 64, timeout: int | None = None) -> bytearray:
        return self.reports.pop(0) if self.reports else bytearray()
