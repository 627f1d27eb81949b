"""TensorBoard event files of a training (train.tensorboard): a real
training's file parsed with Debian's python3-protobuf against TensorFlow's
published message definitions (tests/tensorboard/event_subset.proto), its
TFRecord framing checked with an independent CRC-32C."""
import csv
import re
import struct
from pathlib import Path

import pytest

import pathfollow
from conftest import TINY_TRAIN

PROTO = Path(__file__).resolve().parents[3] / "tests" / "tensorboard" / "event_subset.proto"

_TYPES = {"double": 1, "float": 2, "int64": 3, "string": 9}  # FieldDescriptorProto.Type


def _crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


def _masked(crc):
    return (((crc >> 15) | (crc << 17)) + 0xA282EAD8) & 0xFFFFFFFF


def _message_classes():
    """Event and Summary classes built from the .proto file with descriptor_pb2
    (no protoc needed): its messages, fields, labels and numbers."""
    protobuf = pytest.importorskip(
        "google.protobuf", reason="python3-protobuf is not installed (apt-get install python3-protobuf)")
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    text = re.sub(r"//[^\n]*", "", PROTO.read_text())
    fdp = descriptor_pb2.FileDescriptorProto(name="event_subset.proto", package="tensorflow", syntax="proto3")
    stack = []  # (DescriptorProto, full name) of the open messages; None for a oneof
    for token in re.finditer(r"message\s+(\w+)\s*\{|oneof\s+(\w+)\s*\{|\}|"
                             r"(repeated\s+)?(\w+)\s+(\w+)\s*=\s*(\d+)\s*;", text):
        if token.group(1):
            parent = next((m for m in reversed(stack) if m), None)
            msg = (parent[0].nested_type.add() if parent else fdp.message_type.add())
            msg.name = token.group(1)
            stack.append((msg, (parent[1] if parent else ".tensorflow") + "." + msg.name))
        elif token.group(2):
            msg = next(m for m in reversed(stack) if m)
            msg[0].oneof_decl.add(name=token.group(2))
            stack.append(None)
        elif token.group(0) == "}":
            stack.pop()
        elif token.group(5):
            in_oneof = stack[-1] is None
            msg = next(m for m in reversed(stack) if m)
            f = msg[0].field.add(name=token.group(5), number=int(token.group(6)))
            f.label = f.LABEL_REPEATED if token.group(3) else f.LABEL_OPTIONAL
            if token.group(4) in _TYPES:
                f.type = _TYPES[token.group(4)]
            else:  # a message type: nested in the current message, or top level
                f.type = f.TYPE_MESSAGE
                nested = [n.name for n in msg[0].nested_type]
                f.type_name = msg[1] + "." + token.group(4) if token.group(4) in nested else ".tensorflow." + token.group(4)
            if in_oneof:
                f.oneof_index = len(msg[0].oneof_decl) - 1
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fdp)
    desc = pool.FindMessageTypeByName("tensorflow.Event")
    if hasattr(message_factory, "GetMessageClass"):
        return message_factory.GetMessageClass(desc)
    return message_factory.MessageFactory(pool).GetPrototype(desc)


def _records(data):
    at = 0
    while at < len(data):
        header = data[at:at + 8]
        (length,) = struct.unpack("<Q", header)
        (length_crc,) = struct.unpack("<I", data[at + 8:at + 12])
        assert length_crc == _masked(_crc32c(header)), f"length crc of the record at byte {at}"
        payload = data[at + 12:at + 12 + length]
        (data_crc,) = struct.unpack("<I", data[at + 12 + length:at + 16 + length])
        assert data_crc == _masked(_crc32c(payload)), f"data crc of the record at byte {at}"
        yield payload
        at += 16 + length


def test_a_trainings_event_file_parses_against_tensorflows_messages(tmp_path):
    Event = _message_classes()
    run = tmp_path / "run"
    s = pathfollow.train(run, overrides=dict(TINY_TRAIN, **{"train.tensorboard": True}), quiet=True)
    assert s["finished"]
    files = sorted((run / "tensorboard").glob("events.out.tfevents.*"))
    assert len(files) == 1, files
    events = []
    for payload in _records(files[0].read_bytes()):
        e = Event()
        e.ParseFromString(payload)
        assert e.SerializeToString() == payload, "every field of the record is one the published messages define"
        events.append(e)
    assert events[0].WhichOneof("what") == "file_version"
    assert events[0].file_version == "brain.Event:2"
    scalars = [{v.tag: v.simple_value for v in e.summary.value} for e in events[1:]]
    assert all(e.WhichOneof("what") == "summary" for e in events[1:])
    episodes = [(e.step, d) for e, d in zip(events[1:], scalars) if "rollout/ep_rew_mean" in d]
    validations = [(e.step, d) for e, d in zip(events[1:], scalars) if "eval/mean_reward" in d]

    with open(run / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(episodes) == len(rows) == 3
    returns = []
    for (step, d), row in zip(episodes, rows):
        assert step == int(row["total_steps"])
        assert d["time/total_timesteps"] == pytest.approx(int(row["total_steps"]))
        assert d["episode/return"] == pytest.approx(float(row["return"]), rel=1e-6, abs=1e-4)
        assert d["train/critic_loss"] == pytest.approx(float(row["critic_loss"]), rel=1e-6, abs=1e-6)
        assert d["train/learning_rate"] == pytest.approx(float(row["actor_lr"]), rel=1e-6)
        returns.append(float(row["return"]))
        assert d["rollout/ep_rew_mean"] == pytest.approx(sum(returns) / len(returns), rel=1e-5, abs=1e-4)
        assert d["rollout/ep_len_mean"] > 0 and d["time/fps"] > 0
    with open(run / "validation.csv", newline="") as f:
        vrows = list(csv.DictReader(f))
    assert len(validations) == len(vrows) >= 1
    for (step, d), row in zip(validations, vrows):
        assert step == int(rows[int(row["episode"]) - 1]["total_steps"])
        assert d["eval/avg_cte"] == pytest.approx(float(row["avg_cte"]), rel=1e-6, abs=1e-6)
        assert d["eval/completed"] == int(row["tracks_completed"])
