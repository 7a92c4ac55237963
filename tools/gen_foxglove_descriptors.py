#!/usr/bin/env python3
"""Regenerate converters/src/mcap/schemas/*.bin: the protobuf FileDescriptorSets (with imports) of the
Foxglove schemas the MCAP exporter writes, taken from PyPI `foxglove-schemas-protobuf` (MIT).

    python3 -m pip install foxglove-schemas-protobuf
    python3 tools/gen_foxglove_descriptors.py
"""
import pathlib

from google.protobuf import descriptor_pb2
from foxglove_schemas_protobuf import FrameTransforms_pb2, SceneUpdate_pb2

OUT = pathlib.Path(__file__).resolve().parent.parent / "converters/src/mcap/schemas"


def descriptor_set(message):
    out = descriptor_pb2.FileDescriptorSet()
    seen = set()

    def add(fd):
        if fd.name in seen:
            return
        seen.add(fd.name)
        for dep in fd.dependencies:
            add(dep)
        proto = descriptor_pb2.FileDescriptorProto()
        fd.CopyToProto(proto)
        out.file.append(proto)

    add(message.DESCRIPTOR.file)
    # Deterministic bytes: the same package version gives the same file.
    return out.SerializeToString(deterministic=True)


for message in (FrameTransforms_pb2.FrameTransforms, SceneUpdate_pb2.SceneUpdate):
    path = OUT / (message.DESCRIPTOR.name + ".bin")
    path.write_bytes(descriptor_set(message))
    print(path.name, path.stat().st_size, "bytes")
