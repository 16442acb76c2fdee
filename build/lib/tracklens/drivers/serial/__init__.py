"""Serial devices: a Hokuyo URG laser (SCIP 2.0) and the robot base's line protocol.

Every port is opened with ``serial.serial_for_url``, so the same code runs on ``/dev/ttyACM0``,
a pty path, ``loop://`` or ``socket://HOST:PORT``.
"""
