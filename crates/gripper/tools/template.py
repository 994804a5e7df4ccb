#!/usr/bin/env python3
"""Regenerates the [apparatus] comments of crates/gripper/src/rhino_xr1.toml from the doc comments
of crates/plant (each field's unit, range and source), beside the values of `piezogrip apparatus`.
Usage: piezogrip apparatus | python3 crates/gripper/tools/template.py > /tmp/apparatus-part.toml
"""
import re, sys, textwrap, pathlib
root = pathlib.Path(__file__).resolve().parents[3] / "crates/plant/src"
structs = {"electronics": ("electronics.rs", "Electronics"), "power": ("power.rs", "PowerStage"),
  "motor": ("motor.rs", "Motor"), "gearbox": ("gearbox.rs", "Gearbox"), "linkage": ("linkage.rs", "Linkage"),
  "object": ("linkage.rs", "Object"), "gauge": ("gauge.rs", "StrainGauge"), "pvdf": ("pvdf.rs", "PvdfSensor"),
  "simulation": ("apparatus.rs", "SimulationParams"), "slip": ("slip.rs", "SlipParams"), "shear": ("shear.rs", "ShearParams")}
def docs(file, name):
    text = (root / file).read_text()
    m = re.search(r"pub struct " + name + r" \{(.*?)\n\}", text, re.S)
    out, cur = {}, []
    for line in m.group(1).splitlines():
        s = line.strip()
        if s.startswith("///"):
            cur.append(s[3:].strip())
        elif s.startswith("pub "):
            f = s[4:].split(":")[0]
            out[f] = " ".join(cur); cur = []
        elif not s.startswith("#"):
            cur = []
    return out
section, d = None, {}
for line in sys.stdin.read().splitlines():
    m = re.match(r"\[(\w+)\]", line)
    if m:
        section = m.group(1); d = docs(*structs[section])
        print(f"[apparatus.{section}]"); continue
    m = re.match(r"(\w+) = ", line)
    if m and section:
        doc = d.get(m.group(1), "")
        doc = re.sub(r"\[`?([^\]`]+)`?\]\([^)]*\)", r"\1", doc)
        doc = re.sub(r"\[`([^`]+)`\]", r"\1", doc).replace("`", "")
        for w in textwrap.wrap(doc, 96):
            print("# " + w)
    elif m and section is None and m.group(1) == "name":
        print("[apparatus]\n# Free text: where this apparatus comes from.")
    print(line)
