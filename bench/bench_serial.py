"""Serial drivers: cost of decoding a URG-04LX scan and a base line, and the scan rate the
driver reaches through a pty pair against the fake URG sending as fast as it can.

    python -m bench.bench_serial
"""

from __future__ import annotations

import time

from tracklens.drivers.messages import Odometry
from tracklens.drivers.serial.base import format_odometry, parse_line
from tracklens.drivers.serial.scip import (
    UrgLaser,
    UrgParameters,
    parse_response,
    scan_from_response,
)

from tests.serial_peers import FakeUrg, PtyPeer

REPEATS = 2000


def _per_call_us(fn, repeats: int = REPEATS) -> float:
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - start) / repeats * 1e6


def main() -> None:
    fake = FakeUrg()
    fake.respond(b"SCIP2.0")
    params = UrgParameters.from_pp(fake.respond(b"PP").split(b"\n")[2:-2])
    command = "MD0044072501000"
    fake.respond(command.encode())
    block = fake.stream(1).split(b"\n")[:-2]
    us = _per_call_us(lambda: scan_from_response(parse_response(command, block, ok=("99",)),
                                                 params, command))  # fmt: skip
    print(f"SCIP scan decode (682 steps, {sum(map(len, block))} bytes): {us:.0f} us")
    line = format_odometry(Odometry(123_456_000_000, 1.2345, -0.5, 0.7854, 0.3, 0.0, 0.1))
    print(f"base ODO line parse: {_per_call_us(lambda: parse_line(line)):.1f} us")

    scans = 200
    with PtyPeer(FakeUrg(emit_period_s=0.0)) as peer, UrgLaser(peer.path) as laser:
        laser.open()
        laser.start()
        start = time.perf_counter()
        for _ in range(scans):
            laser.read_scan()
        elapsed = time.perf_counter() - start
    print(
        f"URG driver over a pty, the fake sending flat out (its Python encoding bounds it): "
        f"{scans / elapsed:.0f} scans/s, {elapsed / scans * 1e3:.2f} ms a scan "
        "(a URG-04LX sends 10/s)"
    )


if __name__ == "__main__":
    main()
