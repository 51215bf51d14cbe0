"""Keep the CPUs out of deep idle states while a 1 kHz loop runs.

A Linux PM QoS request: write the largest tolerable wake-up latency in microseconds (a 32-bit int)
to /dev/cpu_dma_latency and keep the file open; closing it (or the process ending) withdraws the
request. This is what cyclictest and real-time robot set-ups do. With 0, idle CPUs poll instead of
halting: a thread wakes without the halt's exit cost (on this project's 2-core VM a publish to
another process went from ~120 to ~35 us), at the price of idle CPUs staying busy for the host.
Opening the device needs root or a udev rule granting write access.
"""

from __future__ import annotations

import os
import struct

DEVICE = "/dev/cpu_dma_latency"
_INT32 = struct.Struct("=i")


class CpuLatencyRequest:
    """An open request; `release()` (or the end of the process) withdraws it."""

    def __init__(self, fd: int, max_us: int, device: str):
        self.fd, self.max_us, self.device = fd, max_us, device

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    @property
    def held(self) -> bool:
        return self.fd is not None


MAX_LATENCY_US = 1_000_000  # a bound beyond a second is no bound a control loop could use


def latency_setting(value: int, name: str = "cpu_latency_us") -> int | None:
    """A node parameter's or a command-line option's value: -1 means leave the CPUs' idle states to
    the system (None); an integer >= 0 is the bound to request. Anything else raises ValueError."""
    if value == -1:
        return None
    if value > MAX_LATENCY_US:
        raise ValueError(f"{name} must be at most {MAX_LATENCY_US} (microseconds), got {value}")
    if value < -1:
        raise ValueError(
            f"{name} must be -1 (leave the CPUs' idle states to the system) or an integer "
            f">= 0 (microseconds; 0 keeps idle CPUs polling), got {value}"
        )
    return value


def request_cpu_latency(max_us: int, device: str = DEVICE) -> tuple[CpuLatencyRequest | None, str]:
    """Ask for CPU wake-up latency <= `max_us` microseconds (an integer >= 0).

    Returns (request, message): request is None when the device cannot be opened, and the message
    says why and what to do; the caller decides whether that is an error.
    """
    if isinstance(max_us, bool) or not isinstance(max_us, int) or not 0 <= max_us <= 2**31 - 1:
        raise ValueError(f"the CPU latency request must be an integer number of microseconds >= 0, got {max_us!r}")
    try:
        fd = os.open(device, os.O_WRONLY)
    except OSError as e:
        return None, (
            f"could not open {device} ({e.strerror}): CPUs may enter idle states, which makes wake-ups "
            f"slower; run as root or grant write access to {device} to hold them awake"
        )
    try:
        os.write(fd, _INT32.pack(max_us))
    except OSError as e:
        os.close(fd)
        return None, f"could not write to {device} ({e.strerror}): no CPU latency request held"
    return CpuLatencyRequest(fd, max_us, device), f"holding CPU wake-up latency <= {max_us} us ({device})"


def current_cpu_latency(device: str = DEVICE) -> int | None:
    """The system's effective latency bound in microseconds (all requests combined), or None."""
    try:
        with open(device, "rb") as f:
            data = f.read(_INT32.size)
    except OSError:
        return None
    return _INT32.unpack(data)[0] if len(data) == _INT32.size else None
