"""Driver encoders against vendor check vectors (reference/protocols.md) and vendor SDKs."""

from melomotion.drivers import Command, get_driver
from melomotion.drivers.dynamixel import crc16, packet, stuff, sync_write, unstuff
from melomotion.drivers.maestro import MaestroDriver, crc7
from melomotion.drivers.rcb1 import checksum
from melomotion.robots import load_robot, load_robot_file

AL5A = load_robot("al5a")
KHR1 = load_robot("khr1")
DXL = load_robot_file("examples/robots/dxl_arm.yaml")


def h(s: str) -> bytes:
    return bytes.fromhex(s)


def test_maestro_check_vectors():
    assert crc7(h("83 01")) == 0x17
    assert crc7(h("AA 01 10 00")) == 0x6B
    # 1500 us on channel 0: compact 84 00 70 2E, Pololu protocol AA 0C 04 00 70 2E
    compact = MaestroDriver(AL5A, serial=object())
    assert compact.packet(0x84, bytes([0]) + bytes([0x70, 0x2E])) == h("84 00 70 2E")
    drv = MaestroDriver(AL5A, serial=object())
    drv._speed = {
        c: drv.speed_units(j.name, j.max_speed_dps)
        for j in AL5A.joints
        for c in [j.controllers["maestro"].channel]
    }
    assert drv.encode([Command(0, {"base": 0.0})]) == h("84 00 70 2E")
    pol = MaestroDriver(AL5A, serial=object(), protocol="pololu")
    pol._speed = dict(drv._speed)
    assert pol.encode([Command(0, {"base": 0.0})]) == h("AA 0C 04 00 70 2E")
    crc = MaestroDriver(AL5A, serial=object(), protocol="pololu", crc=True)
    crc._speed = dict(drv._speed)
    pkt = crc.encode([Command(0, {"base": 0.0})])
    assert pkt[:-1] == h("AA 0C 04 00 70 2E") and pkt[-1] == crc7(h("AA 0C 04 00 70 2E"))


def test_dynamixel_check_vectors():
    assert packet(1, 0x01) == h("FF FF FD 00 01 03 00 01 19 4E")
    assert packet(1, 0x03, h("74 00 00 02 00 00")) == h(
        "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"
    )
    assert sync_write(116, 4, {1: 150, 2: 170}) == h(
        "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"
    )
    assert stuff(h("01 FF FF FD 02")) == h("01 FF FF FD FD 02")
    assert unstuff(stuff(h("FF FF FD FF FF FD 00"))) == h("FF FF FD FF FF FD 00")
    assert crc16(b"") == 0


def test_rcb1_checksum_example():
    frame = h("FD 00 03") + bytes([0x2D] * 12)
    assert checksum(frame) == 0x1C
    drv = get_driver("rcb1")(KHR1, serial=object())
    out = drv.encode([Command(0, {"head_pan": 0.0}, {"head_pan": 280.0})])
    assert len(out) == 16 and out[0] == 0xFD and out[1] == 0 and out[-1] == checksum(out[:15])
    assert out[3 + 0] == 90  # head_pan on channel 1 at 0 degrees = 90


def test_asc16_bytes_as_the_thesis_code_sent_them():
    drv = get_driver("asc16")(AL5A, serial=object())
    out = drv.encode(
        [Command(0, {"base": 1357.58 * 60 / 1400, "shoulder": -1357.58 * 60 / 1400}, None, 44.375)]
    )
    # set acceleration [80+ch, acc], move absolute [ch, hi, lo]: base 2994 -> clamps are the gate's job
    assert out == bytes([81, 44, 1, 2994 >> 8, 2994 & 0xFF, 82, 44, 2, 1202 >> 8, 1202 & 0xFF])
    # the acceleration is sent again only when it changes
    assert drv.encode([Command(1, {"base": 0.0}, None, 44.0)]) == bytes([1, 1636 >> 8, 1636 & 0xFF])


def test_ssc32_group_move():
    drv = get_driver("ssc32")(AL5A, serial=object(), probe=False)
    out = drv.encode([Command(0, {"base": 18.0, "head": -9.0}, {"base": 180.0, "head": 180.0})])
    assert out == b"#0P1700#3P1400T100\r"  # 18 degrees at 180 deg/s: 100 ms, both together


def test_a_frames_expected_bytes_are_its_encoding_and_the_bound_is_above_them():
    """A move's timing is reckoned from the bytes its frame most likely takes (the plan's
    ``tx_expected``), its wire budget from an upper bound: on the SSC-32, the ASC16, the RCB-1,
    the Maestro and a Dynamixel bus the expected bytes are the encoder's own, here for the thesis's poses,
    every pulse width's digits, and the accelerations and speeds a channel is told only where
    it was told others; the bound is never under them. At 9600 baud the bound is 4-8 ms over
    an AL5A frame, and moves timed by it took effect that early."""
    cases = [
        ("ssc32", AL5A, {"probe": False}, {"base": 18.0, "head": -9.0}),  # 100 ms: T100
        ("ssc32", AL5A, {"probe": False}, {"base": 60.0, "shoulder": -60.0, "elbow": 0.0}),
        ("asc16", AL5A, {}, {"base": 18.0, "shoulder": -6.8, "elbow": -6.8, "head": 17.0}),
        ("rcb1", KHR1, {}, {j.name: j.home + 5.0 for j in KHR1.joints[:4]}),
        ("rcb1", KHR1, {}, {j.name: j.home - 5.0 for j in KHR1.joints}),
    ]
    for name, robot, opts, targets in cases:
        drv = get_driver(name)(robot, serial=object(), **opts)
        speeds = {n: 180.0 for n in targets} if name == "ssc32" else None
        want = len(drv.encode([Command(0, targets, speeds)]))
        assert drv.expected_frame_bytes(targets) == want, (name, targets)
        assert drv.frame_bytes(list(targets)) >= want
        caps = drv.capabilities()
        assert caps.tx_expected(targets) == drv.transmit_time(want)
    # the ASC16 tells a channel's acceleration only where it was told another: the bytes
    # expected with an acceleration are the encoder's from its state, frame after frame
    drv = get_driver("asc16")(AL5A, serial=object())
    caps = drv.capabilities()
    targets = {"base": 18.0, "shoulder": -6.8, "elbow": -6.8, "head": 17.0}
    for acc, extra in ((20.0, 2), (20.0, 0), (None, 0), (35.4, 2), (35.0, 0), (300.0, 2)):
        expected = drv.expected_frame_bytes(targets, acc)
        assert caps.tx_expected(targets, acc) == drv.transmit_time(expected)
        assert (
            expected
            == (3 + extra) * len(targets)
            == len(drv.encode([Command(0, targets, None, acc)]))
        )
    drv.encode([Command(0, {"base": 0.0}, None, 9.0)])  # one channel told another
    assert drv.expected_frame_bytes(targets, 255.0) == 3 * 4 + 2
    # the Maestro tells a channel its speed only where it was told another: a listener's moves
    # on the beat, at the limits, are half the bound, its slow way home is not
    for opts in ({"probe": False}, {"protocol": "pololu", "crc": True, "probe": False}):
        drv = get_driver("maestro")(AL5A, serial=object(), **opts)
        caps = drv.capabilities()
        limits = {n: AL5A.joint(n).max_speed_dps for n in targets}
        slow = {n: v * 0.25 for n, v in limits.items()}
        for speeds in (None, None, slow, slow, limits, {"base": 10.0}):
            expected = drv.expected_frame_bytes(targets, None, speeds)
            assert caps.tx_expected(targets, speeds=speeds) == drv.transmit_time(expected)
            assert expected == len(drv.encode([Command(0, targets, speeds)])), (opts, speeds)
            assert drv.frame_bytes(list(targets)) >= expected
        packet = drv.frame_bytes(list(targets)) // (2 * len(targets))  # 4 bytes, or 7
        assert drv.expected_frame_bytes(targets) == 5 * packet  # the base told 10 deg/s before
    # a Dynamixel bus: one sync write of goals, and one of profile velocities only where a
    # servo was told another; reckoning a frame tells the servos nothing
    drv = get_driver("dynamixel")(DXL, serial=object(), probe=False)
    drv._velocity = {
        drv.channel(n).channel: drv.velocity_units(DXL.joint(n).max_speed_dps)
        for n in DXL.joint_names
    }  # as on_open leaves it
    caps = drv.capabilities()
    dxl = {"waist": 30.0, "shoulder": -45.0, "elbow": 20.0, "wrist": -10.0}
    assert drv.expected_frame_bytes(dxl) == 14 + 5 * 4  # 34 bytes: the goals alone
    for speeds in (None, {"waist": 40.0}, {"waist": 40.0}, None, {"elbow": 90.0, "wrist": 5.0}):
        expected = drv.expected_frame_bytes(dxl, None, speeds)
        assert caps.tx_expected(dxl, speeds=speeds) == drv.transmit_time(expected)
        assert drv.expected_frame_bytes(dxl, None, speeds) == expected  # nothing was told
        assert expected == len(drv.encode([Command(0, dxl, speeds)])), speeds
        assert drv.frame_bytes(list(dxl)) >= expected
    assert drv.expected_frame_bytes({"waist": 0.0}) == 14 + 5  # told its limit last
    assert drv.expected_frame_bytes({"elbow": 0.0}) == 14 + 5 + 14 + 5  # back to its limit
    # the SSC-32's pulse widths of three digits and four, channels of one digit and two
    drv = get_driver("ssc32")(load_robot("al5a"), serial=object(), probe=False)
    for deg in (-89.0, -30.0, 0.0, 45.0, 89.0):
        t = {"base": deg}
        assert drv.expected_frame_bytes(t) == len(drv.encode([Command(0, t, {"base": 1.8 * 90})]))


class _FakeSDKPort:
    """What dynamixel_sdk's PacketHandler needs of a PortHandler, recording the bytes."""

    def __init__(self):
        self.is_using = False
        self.written = b""

    def clearPort(self):
        pass

    def writePort(self, packet):
        self.written += bytes(packet)
        self.is_using = False
        return len(packet)


def test_dynamixel_matches_the_official_sdk():
    import dynamixel_sdk as sdk

    ph = sdk.PacketHandler(2.0)
    port = _FakeSDKPort()
    ph.write4ByteTxOnly(port, 1, 116, 512)
    assert port.written == packet(
        1, 0x03, (116).to_bytes(2, "little") + (512).to_bytes(4, "little")
    )
    port.written = b""
    gsw = sdk.GroupSyncWrite(port, ph, 116, 4)
    for dxl_id, v in {11: 2048, 12: 1000, 13: 4095, 14: 0}.items():
        gsw.addParam(dxl_id, list(v.to_bytes(4, "little")))
    ph.syncWriteTxOnly = lambda p, a, n, param, plen: ph.txPacket(p, _sync_tx(a, n, param, plen))
    gsw.txPacket()
    ours = get_driver("dynamixel")(DXL, serial=object(), probe=False)
    ours._velocity = {i: ours.velocity_units(180) for i in (11, 12, 13, 14)}
    deg = {
        "waist": 0.0,
        "shoulder": (1000 - 2048) * 360 / 4096,
        "elbow": (4095 - 2048) * 360 / 4096 - 0.01,
        "wrist": -2048 * 360 / 4096,
    }
    mine = ours.encode([Command(0, deg)])
    assert mine == port.written
    # byte stuffing agrees with the SDK's stuffer. (Its Python txPacket drops the list that
    # addStuffing returns when stuffing lengthens the packet, so it puts unstuffed bytes on the
    # wire; the SDK's addStuffing + updateCRC pair is the reference here.)
    params = (116).to_bytes(2, "little") + (0xFDFFFF).to_bytes(4, "little")
    tx = [0xFF, 0xFF, 0xFD, 0x00, 1, len(params) + 3, 0, 0x03, *params, 0, 0]
    tx = ph.addStuffing(tx)
    n = tx[5] | (tx[6] << 8)
    crc = ph.updateCRC(0, tx, n + 7 - 2)
    expected = bytes(tx[: n + 5]) + bytes([crc & 0xFF, crc >> 8])
    assert packet(1, 0x03, params) == expected
    assert expected.count(b"\xff\xff\xfd\xfd") == 1


def _sync_tx(start_address, data_length, param, param_length):
    pkt = [0] * (param_length + 14)
    pkt[4] = 0xFE
    pkt[5], pkt[6] = (param_length + 7) & 0xFF, (param_length + 7) >> 8
    pkt[7] = 0x83
    pkt[8], pkt[9] = start_address & 0xFF, start_address >> 8
    pkt[10], pkt[11] = data_length & 0xFF, data_length >> 8
    pkt[12 : 12 + param_length] = param[:param_length]
    return pkt


class _FakeUSB:
    def __init__(self):
        self.transfers = []

    def ctrl_transfer(self, request_type, request, wValue=0, wIndex=0, *args, **kwargs):
        self.transfers.append((request, wValue, wIndex))


def test_maestro_targets_match_maestro_servo():
    from maestro.channel import Channel
    from maestro.enums import ChannelMode, Request

    class FakeMaestro:
        dev = _FakeUSB()

    fake = FakeMaestro()
    drv = MaestroDriver(AL5A, serial=object())
    drv._speed = {
        c: drv.speed_units(j.name, j.max_speed_dps)
        for j in AL5A.joints
        for c in [j.controllers["maestro"].channel]
    }
    for ch, us in [(0, 1000), (1, 1500), (2, 1789), (3, 2000)]:
        Channel(fake, ch, ChannelMode.Servo).target = us
        name = AL5A.joint_names[ch]
        deg = (us - 1500) * 180 / 2000
        pkt = drv.encode([Command(0, {name: deg})])
        assert pkt[0] == 0x84 and pkt[1] == ch
        request, value, index = fake.dev.transfers[-1]
        assert request == Request.SetTarget and index == ch
        assert pkt[2] | (pkt[3] << 7) == value  # the same quarter-microsecond target
