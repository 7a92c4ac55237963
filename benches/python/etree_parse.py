"""Plain-Python baseline for the MMM XML read benchmark (see BENCHMARKS.md).

Parses an MMM 2.0 file with xml.etree and turns every sensor's measurements into float arrays
(lists of floats per measurement, as a typical research script does), the same work
`mmm::xml::read_bytes` does. Usage: python3 benches/python/etree_parse.py target/bench-data/mmm_large.xml [repeats]
"""
import os
import sys
import time
import xml.etree.ElementTree as ET


def parse(path):
    root = ET.parse(path).getroot()
    values = 0
    motions = []
    for motion in root.iter("Motion"):
        sensors = []
        for sensor in motion.iter("Sensor"):
            rows = []
            for m in sensor.iter("Measurement"):
                t = float(m.get("timestep"))
                row = [t]
                for child in m:
                    row.extend(float(x) for x in (child.text or "").split())
                rows.append(row)
                values += len(row)
            sensors.append((sensor.get("type"), rows))
        motions.append((motion.get("name"), sensors))
    return motions, values


def main():
    path = sys.argv[1]
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    size = os.path.getsize(path)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        _, values = parse(path)
        best = min(best, time.perf_counter() - start)
    print(f"xml.etree parse-to-floats: {size / 1e6:.1f} MB, {values} values, best of {repeats}: "
          f"{best:.3f} s = {size / best / 1e6:.1f} MB/s")


if __name__ == "__main__":
    main()
