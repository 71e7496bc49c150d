#!/usr/bin/env python3
"""Interop check: the official ROBOTIS DynamixelSDK (PyPI `dynamixel-sdk`) as an independent
client against `nbh dxl emulate` on a pty.

Usage: dxl_sdk_interop.py --port /dev/pts/N --protocol 1|2 --servos N [--baud B]

Protocol 1 (RX-64 chain): ping, read, write, sync-write.
Protocol 2 (XM430 chain): ping, read, write, sync-write, sync-read, bulk-read, EEPROM rule.
Known SDK 4.1.0 bugs avoided (shared/reference/dynamixel.md section 3): P1 GroupBulkRead is
not used; P2 packets go out unstuffed, so no payload contains FF FF FD.

Prints one `ok ...` line per check; exits 0 when all pass, 1 on the first failure, 2 when
the SDK is missing (the caller decides whether that is a skip or a failure).
"""

import argparse
import sys

try:
    import dynamixel_sdk as sdk
except ImportError as error:  # the Rust test turns this into a skip or a CI failure
    print(f"missing: dynamixel_sdk ({error}); install with `python3 -m pip install dynamixel-sdk`")
    sys.exit(2)

COMM_SUCCESS = sdk.COMM_SUCCESS


def fail(what):
    print(f"FAIL {what}")
    sys.exit(1)


def check(what, comm, err, ph):
    if comm != COMM_SUCCESS:
        fail(f"{what}: {ph.getTxRxResult(comm)}")
    if err != 0:
        fail(f"{what}: servo error {ph.getRxPacketError(err)}")


def protocol1(port, ph, n):
    for dxl_id in range(1, n + 1):
        model, comm, err = ph.ping(port, dxl_id)
        check(f"ping {dxl_id}", comm, err, ph)
        if model != 64:
            fail(f"ping {dxl_id}: model {model}, expected 64 (RX-64)")
    print(f"ok ping {n} servos")
    pos, comm, err = ph.read2ByteTxRx(port, 1, 36)
    check("read present position", comm, err, ph)
    if not 400 <= pos <= 624:
        fail(f"present position {pos} is not near the centre 512")
    volt, comm, err = ph.read1ByteTxRx(port, 1, 42)
    check("read present voltage", comm, err, ph)
    if volt != 148:
        fail(f"present voltage {volt}, expected 148 (14.8 V)")
    print("ok read")
    comm, err = ph.write1ByteTxRx(port, 1, 24, 1)
    check("write torque enable", comm, err, ph)
    comm, err = ph.write2ByteTxRx(port, 1, 30, 600)
    check("write goal position", comm, err, ph)
    goal, comm, err = ph.read2ByteTxRx(port, 1, 30)
    check("read back goal", comm, err, ph)
    if goal != 600:
        fail(f"goal read back {goal}, expected 600")
    comm, err = ph.write2ByteTxRx(port, 1, 36, 5)
    if comm != COMM_SUCCESS or not (err & 0x08):
        fail(f"writing read-only present position: expected a range error, got comm {comm} err {err}")
    print("ok write (and read-only register refused)")
    group = sdk.GroupSyncWrite(port, ph, 30, 2)
    for dxl_id in range(1, n + 1):
        goal = 500 + 10 * dxl_id
        if not group.addParam(dxl_id, [goal & 0xFF, goal >> 8]):
            fail(f"sync write addParam {dxl_id}")
    comm = group.txPacket()
    if comm != COMM_SUCCESS:
        fail(f"sync write: {ph.getTxRxResult(comm)}")
    for dxl_id in range(1, n + 1):
        goal, comm, err = ph.read2ByteTxRx(port, dxl_id, 30)
        check(f"read back sync-written goal {dxl_id}", comm, err, ph)
        if goal != 500 + 10 * dxl_id:
            fail(f"servo {dxl_id}: goal {goal} after sync write, expected {500 + 10 * dxl_id}")
    print("ok sync write")


def protocol2(port, ph, n):
    for dxl_id in range(1, n + 1):
        model, comm, err = ph.ping(port, dxl_id)
        check(f"ping {dxl_id}", comm, err, ph)
        if model != 1020:
            fail(f"ping {dxl_id}: model {model}, expected 1020 (XM430-W350)")
    print(f"ok ping {n} servos")
    pos, comm, err = ph.read4ByteTxRx(port, 1, 132)
    check("read present position", comm, err, ph)
    if not 1900 <= pos <= 2200:
        fail(f"present position {pos} is not near the centre 2048")
    print("ok read")
    comm, err = ph.write1ByteTxRx(port, 1, 64, 1)
    check("write torque enable", comm, err, ph)
    comm, err = ph.write1ByteTxRx(port, 1, 9, 0)
    if comm != COMM_SUCCESS or (err & 0x7F) != 7:
        fail(f"EEPROM write with torque on: expected an access error (7), got comm {comm} err {err}")
    comm, err = ph.write4ByteTxRx(port, 1, 116, 2148)
    check("write goal position", comm, err, ph)
    goal, comm, err = ph.read4ByteTxRx(port, 1, 116)
    check("read back goal", comm, err, ph)
    if goal != 2148:
        fail(f"goal read back {goal}, expected 2148")
    print("ok write (and EEPROM locked while torque is on)")
    group = sdk.GroupSyncWrite(port, ph, 116, 4)
    for dxl_id in range(1, n + 1):
        goal = 2000 + 20 * dxl_id
        if not group.addParam(dxl_id, list(goal.to_bytes(4, "little"))):
            fail(f"sync write addParam {dxl_id}")
    comm = group.txPacket()
    if comm != COMM_SUCCESS:
        fail(f"sync write: {ph.getTxRxResult(comm)}")
    print("ok sync write")
    reader = sdk.GroupSyncRead(port, ph, 116, 4)
    for dxl_id in range(1, n + 1):
        reader.addParam(dxl_id)
    comm = reader.txRxPacket()
    if comm != COMM_SUCCESS:
        fail(f"sync read: {ph.getTxRxResult(comm)}")
    for dxl_id in range(1, n + 1):
        if not reader.isAvailable(dxl_id, 116, 4):
            fail(f"sync read: no data from {dxl_id}")
        goal = reader.getData(dxl_id, 116, 4)
        if goal != 2000 + 20 * dxl_id:
            fail(f"sync read: servo {dxl_id} goal {goal}, expected {2000 + 20 * dxl_id}")
    print("ok sync read (confirms the sync write)")
    bulk = sdk.GroupBulkRead(port, ph)
    for dxl_id in range(1, n + 1):
        # Alternate registers so that the per-servo addresses matter.
        addr, length = (144, 2) if dxl_id % 2 else (146, 1)
        if not bulk.addParam(dxl_id, addr, length):
            fail(f"bulk read addParam {dxl_id}")
    comm = bulk.txRxPacket()
    if comm != COMM_SUCCESS:
        fail(f"bulk read: {ph.getTxRxResult(comm)}")
    for dxl_id in range(1, n + 1):
        addr, length = (144, 2) if dxl_id % 2 else (146, 1)
        if not bulk.isAvailable(dxl_id, addr, length):
            fail(f"bulk read: no data from {dxl_id}")
        value = bulk.getData(dxl_id, addr, length)
        ok = 100 <= value <= 130 if addr == 144 else 20 <= value <= 90
        if not ok:
            fail(f"bulk read: servo {dxl_id} register {addr} = {value} is implausible")
    print("ok bulk read (voltage and temperature)")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--port", required=True)
    parser.add_argument("--protocol", type=int, choices=[1, 2], required=True)
    parser.add_argument("--servos", type=int, default=3)
    parser.add_argument("--baud", type=int, default=1_000_000)
    args = parser.parse_args()
    port = sdk.PortHandler(args.port)
    if not port.openPort():
        fail(f"cannot open {args.port}")
    if not port.setBaudRate(args.baud):
        fail(f"cannot set {args.baud} baud")
    ph = sdk.PacketHandler(float(args.protocol))
    try:
        if args.protocol == 1:
            protocol1(port, ph, args.servos)
        else:
            protocol2(port, ph, args.servos)
    finally:
        port.closePort()
    print("all interop checks passed")


if __name__ == "__main__":
    main()
