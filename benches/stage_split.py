#!/usr/bin/env python3
"""Per-stage CPU split of a `railimpact run` profile (docs/benchmarks.md, "Where the default
run spends its time"):

    perf record -F 400 --call-graph dwarf,32768 -o perf.data railimpact run --out /tmp/o
    perf script -i perf.data -F comm,tid,ip,sym > stacks.txt
    benches/stage_split.py stacks.txt 400

Each sample goes to the stage of the innermost stage function on its stack (work stolen by a
rayon thread carries the stack of the thread that stole it, so the BEM, the field-track
solves, the pass-by's sum over sources, the wheel's band power, the equivalent roughness and
the output files are recognised by their own modules first); the time loops are split into flat and
baseline by the closure of `simulate_with_stages` they run under, and into non-Hertz and the
rest by whether the non-Hertz law is on the stack. The second argument, the sampling rate
in Hz, turns sample counts into CPU seconds."""
import collections
import sys

MARKERS = [
    ("wheel radiation", "railimpact::bem::"),
    ("noise stage (field track)", "noise::moving::condensed_responses"),
    ("noise stage (field track)", "noise::field::"),
    ("track basis", "ModalBasis>::load_or_compute"),
    ("wheel basis", "WheelModalBasis>::load_or_compute"),
    ("wheel radiation", "wheel_radiation"),
    ("noise stage (field track)", "NoiseStage::new"),
    ("analysis (spectra, sound power, eq. roughness)", "noise::wheel_power::"),
    ("analysis (spectra, sound power, eq. roughness)", "noise::equivalent_roughness::"),
    ("analysis (spectra, sound power, eq. roughness)", "Analysis::model"),
    ("pass-by", "railimpact::passby::"),
    ("pass-by", "::pass_by"),
    ("geometry", "GeometryStage::new"),
    ("prepare (other)", "Prepared::new"),
    ("time loops", "simulate_cancellable"),
    ("output (csv, json, plots)", "railimpact::output::"),
    ("output (csv, json, plots)", "run_cmd::write_"),
]
BASELINE = "simulate_with_stages::{closure#3}::{closure_env#1}"
FLAT = "simulate_with_stages::{closure_env#2}"


def classify(frames):
    for f in frames:  # innermost first
        for name, pattern in MARKERS:
            if pattern not in f:
                continue
            if name != "time loops":
                return name
            case = "flat"
            for g in frames:
                if BASELINE in g:
                    case = "baseline"
                    break
                if FLAT in g:
                    break
            law = "non-Hertz" if any("NonHertz" in g for g in frames) else "Hertz and loop"
            return f"time loop, {case}, {law}"
    return "other (start-up, idle rayon workers, libc)"


def main():
    counts = collections.Counter()
    frames = []
    with open(sys.argv[1]) as stacks:
        for line in stacks:
            if line.startswith("\t"):
                frames.append(line.strip())
            else:
                if frames:
                    counts[classify(frames)] += 1
                frames = []
    if frames:
        counts[classify(frames)] += 1
    total = sum(counts.values())
    rate = float(sys.argv[2]) if len(sys.argv) > 2 else None
    for name, n in counts.most_common():
        cpu = f"  {n / rate:6.2f} s" if rate else ""
        print(f"{name:50s} {100 * n / total:5.1f} %{cpu}")
    print(f"samples: {total}")


if __name__ == "__main__":
    main()
