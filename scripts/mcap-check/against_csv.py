"""Decodes every message of protobuf MCAP recordings with the official Python reader and its
protobuf support (`mcap-protobuf-support`: each message decoded through the `FileDescriptorSet` the
recording carries, no nbar code involved), and checks each state message against the CSV of the same
run, value by value, to the last bit: `against_csv.py REC.mcap RUN.csv [REC.mcap RUN.csv ...]`."""
import csv
import math
import struct
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def bits(x):
    return struct.pack("<d", x)


def same(csv_field, value, what):
    """A CSV field against a decoded double: the same double, sign of zero included."""
    assert csv_field != "", f"{what}: empty in the CSV, {value} in the recording"
    got = float(csv_field)
    assert bits(got) == bits(value), f"{what}: {csv_field} in the CSV, {value!r} in the recording"


args = sys.argv[1:]
for path, csv_path in zip(args[::2], args[1::2]):
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    column = {name: k for k, name in enumerate(header)}
    states = scenes = compared = 0
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert channel.message_encoding == "protobuf" and schema.encoding == "protobuf", channel
            if channel.topic == "/nbar/scene":
                assert schema.name == "foxglove.SceneUpdate"
                entity = decoded.entities[0]
                assert entity.frame_id == "world" and len(entity.spheres) > 0
                assert entity.timestamp.seconds * 10**9 + entity.timestamp.nanos == message.log_time
                scenes += 1
                continue
            assert schema.name == "nbar.State" and channel.topic == "/nbar/state"
            row = rows[states]
            states += 1
            assert int(row[column["step"]]) == decoded.step, (row[0], decoded.step)
            same(row[column["t"]], decoded.t, f"step {decoded.step} t")
            values = []
            covered = {"step", "t"}
            for d in decoded.drivers:
                values += [(f"driver.{d.name}.{k}", getattr(d, k)) for k in ("value", "rate", "accel")]
            for v in decoded.vectors:
                values += [(f"{v.name}.{k}", getattr(v, k)) for k in ("r", "theta", "v", "omega", "a", "alpha")]
            for j in decoded.joints:
                values += [(f"{j.name}.{k}", getattr(j, k)) for k in ("x", "y", "vx", "vy", "ax", "ay")]
            for c in decoded.centres:
                if c.defined:
                    values += [(f"{c.name}.x", c.x), (f"{c.name}.y", c.y)]
                    assert row[column[f"{c.name}.at_infinity"]] == ("1" if c.at_infinity else "0")
                else:
                    assert row[column[f"{c.name}.x"]] == "", f"step {decoded.step}: centre {c.name}"
                covered |= {f"{c.name}.x", f"{c.name}.y", f"{c.name}.at_infinity"}
            for force in decoded.forces:
                if force.defined:
                    values.append((force.name, force.value))
                else:
                    assert row[column[force.name]] == "", f"step {decoded.step}: {force.name}"
                covered.add(force.name)
            if not decoded.forces_solved:
                assert not decoded.forces
                covered |= {name for name in header if row[column[name]] == ""}
            for name, value in values:
                same(row[column[name]], value, f"step {decoded.step} {name}")
                compared += 1
                covered.add(name)
            # Every column of the CSV is in the message.
            assert covered == set(header), f"step {decoded.step}: not in the message: {set(header) - covered}"
    assert states == len(rows) == scenes, (states, len(rows), scenes)
    print(f"{path}: python mcap-protobuf-support OK: {states} states equal to {csv_path} to the last bit ({compared} values), {scenes} scenes")
