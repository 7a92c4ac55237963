#!/usr/bin/env python3
"""Independent check of an MCAP file written by `mmm`: read it with the PyPI `mcap` reader (CRCs
validated), decode every protobuf message with `mcap-protobuf-support` and every ROS 2 CDR message
with `mcap-ros2-support`, and check what Foxglove needs. Prints a JSON summary; exit 1 on a problem.

    python3 -m pip install mcap mcap-protobuf-support mcap-ros2-support foxglove-schemas-protobuf
    python3 tools/check_mcap.py FILE.mcap [--expect-topics /tf,/skeleton]

Checks: CRCs and summary readable; log times non-decreasing; every message decodes with its
channel's schema; Foxglove schema names; protobuf schemas identical to the official
`foxglove-schemas-protobuf` descriptors (when that package is installed); `/tf` transforms have
unit quaternions and parents that are `world` or another frame; SceneUpdate entities live in `world`.
"""
import json
import math
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoders
from mcap_ros2.decoder import DecoderFactory as Ros2Decoders


def fail(problem):
    print(json.dumps({"ok": False, "problem": problem}))
    sys.exit(1)


def official_descriptor(name):
    try:
        import foxglove_schemas_protobuf  # noqa: F401
        from google.protobuf import descriptor_pb2
    except ImportError:
        return None
    module = __import__("foxglove_schemas_protobuf." + name.split(".")[-1] + "_pb2", fromlist=["x"])
    message = getattr(module, name.split(".")[-1])
    files = {}

    def add(fd):
        if fd.name in files:
            return
        for dep in fd.dependencies:
            add(dep)
        proto = descriptor_pb2.FileDescriptorProto()
        fd.CopyToProto(proto)
        files[fd.name] = proto

    add(message.DESCRIPTOR.file)
    return files


def check_schema(schema):
    if schema.encoding != "protobuf":
        return
    from google.protobuf import descriptor_pb2

    official = official_descriptor(schema.name)
    if official is None:
        return
    embedded = descriptor_pb2.FileDescriptorSet()
    embedded.ParseFromString(schema.data)
    ours = {f.name: f for f in embedded.file}
    for name, proto in official.items():
        if ours.get(name) != proto:
            fail(f"schema {schema.name}: {name} differs from foxglove-schemas-protobuf")


def main():
    path = sys.argv[1]
    expect = []
    if "--expect-topics" in sys.argv:
        expect = sys.argv[sys.argv.index("--expect-topics") + 1].split(",")
    counts = {}
    last_time = -1
    seen_schemas = set()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[ProtobufDecoders(), Ros2Decoders()])
        summary = reader.get_summary()
        if summary is None:
            fail("no summary section")
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            if schema.id not in seen_schemas:
                check_schema(schema)
                seen_schemas.add(schema.id)
            if message.log_time < last_time:
                fail(f"log time decreases at {channel.topic} sequence {message.sequence}")
            last_time = message.log_time
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if schema.name == "foxglove.FrameTransforms":
                frames = {t.child_frame_id for t in decoded.transforms}
                for t in decoded.transforms:
                    q = t.rotation
                    if abs(math.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2) - 1) > 1e-9:
                        fail(f"{t.child_frame_id}: rotation is not a unit quaternion")
                    if t.parent_frame_id != "world" and t.parent_frame_id not in frames:
                        fail(f"{t.child_frame_id}: unknown parent {t.parent_frame_id}")
                    if t.timestamp.seconds * 10**9 + t.timestamp.nanos != message.log_time:
                        fail(f"{t.child_frame_id}: timestamp differs from the log time")
            elif schema.name == "foxglove.SceneUpdate":
                for e in decoded.entities:
                    if e.frame_id != "world" or not e.id:
                        fail(f"{channel.topic}: entity {e.id!r} in frame {e.frame_id!r}")
            elif schema.name == "sensor_msgs/msg/JointState":
                if len(decoded.position) != len(decoded.name):
                    fail("joint state: names and positions differ in length")
            elif schema.name == "std_msgs/msg/String":
                if "<robot" not in decoded.data:
                    fail(f"{channel.topic}: not a URDF")
        library = reader.get_header().library
        attachments = [a.name for a in reader.iter_attachments()]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    missing = [t for t in expect if t not in counts]
    if missing:
        fail(f"topics missing: {missing}")
    print(json.dumps({
        "ok": True,
        "library": library,
        "topics": counts,
        "attachments": attachments,
        "metadata": metadata,
    }))


if __name__ == "__main__":
    main()
