#!/usr/bin/env python3
"""Thigh and shank cluster-marker offsets of fit/marker_sets/opensim-gait10dof18musc.toml,
from the marker locations registered in OpenSim's scaled model (the same information OpenSim's IK
is given), expressed on the MMM reference model's segments.

    python3 tools/osim_cluster_offsets.py ../shared/peers/opensim/data/Gait10dof18musc/subject01.osim

OpenSim body frames: x forward, y up, z right; femur origin at the hip, tibia origin at the knee,
ankle at (0, -0.425065, 0) in the tibia. MMM nodes RKsegment_joint / RAsegment_joint sit at the
knee / ankle on the thigh / shank, x right, y forward, z up, in normalised mm (mm per metre of body
height). The knee centre in the femur is the midpoint of the two knee markers.
"""
import sys
import xml.etree.ElementTree as ET

HEIGHT_M = 1.794  # the height the benchmark fits at (our estimate for this subject)
ANKLE_IN_TIBIA = (0.0, -0.425065, 0.0)


def main(path):
    root = ET.parse(path).getroot()
    loc = {
        m.get("name"): [float(v) for v in m.find("location").text.split()]
        for m in root.iter("Marker")
    }
    for side, node in (("R", "R"), ("L", "L")):
        knee = [(a + b) / 2 for a, b in zip(loc[f"{side}.Knee.Lat"], loc[f"{side}.Knee.Med"])]
        for part, origin, segment in (
            ("Thigh", knee, f"{node}Ksegment_joint"),
            ("Shank", ANKLE_IN_TIBIA, f"{node}Asegment_joint"),
        ):
            for where in ("Upper", "Front", "Rear"):
                d = [a - b for a, b in zip(loc[f"{side}.{part}.{where}"], origin)]
                mmm = [d[2], d[0], d[1]]  # OpenSim (x fwd, y up, z right) → MMM (x right, y fwd, z up)
                offset = ", ".join(f"{v * 1000 / HEIGHT_M:.1f}" for v in mmm)
                print(f'{side}.{part}.{where}: segment = "{segment}", offset_mm = [{offset}]')


if __name__ == "__main__":
    main(sys.argv[1])
