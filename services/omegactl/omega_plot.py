#!/usr/bin/env python3
"""Plot omega over time from an estimates CSV (omegactl replay -o, docs/recording.md).

Run by `omegactl plot FILE -o OUT.svg|OUT.png`; installed in share/omegad.
Two panels, as the article's figures 11 and 12: the rate (fused with its
+-sigma band, centripetal, tangential, both gyros about the rotation axis,
the reference) and the error of the estimates against the reference
(ref_omega, else sensor 1's gyro). Columns that are absent are not drawn;
empty fields are gaps. Exit status: 0 written, 2 bad input, 3 matplotlib
missing.
"""
import argparse
import csv
import math
import os
import sys

RAD_TO_DEG = 180.0 / math.pi


def fail(message, status=2):
    sys.stderr.write("omegactl plot: " + message + "\n")
    sys.exit(status)


def read_columns(path):
    """The CSV as {name: [float or nan]}; '#' lines are comments."""
    try:
        handle = open(path, newline="", encoding="utf-8")
    except OSError as error:
        fail("cannot read {}: {}".format(path, error.strerror))
    with handle:
        lines = (line for line in handle if not line.startswith("#"))
        reader = csv.reader(lines)
        header = next(reader, None)
        if not header:
            fail("{}: no column line; expected an estimates CSV from omegactl replay -o".format(path))
        header = [name.strip() for name in header]
        columns = {name: [] for name in header}
        rows = list(reader)
        if rows and len(rows[-1]) < len(header):
            rows.pop()  # a truncated last line, as a crash leaves it
        for number, row in enumerate(rows, start=2):
            if len(row) != len(header):
                fail("{}: data row {} has {} fields, the column line {}".format(
                    path, number - 1, len(row), len(header)))
            for name, cell in zip(header, row):
                if name == "flags":
                    columns[name].append(cell)
                    continue
                cell = cell.strip()
                try:
                    columns[name].append(float(cell) if cell else math.nan)
                except ValueError:
                    fail("{}: row {}, column {}: \"{}\" is not a number".format(path, number, name, cell))
    return columns


def correlation(a, b):
    pairs = [(x, y) for x, y in zip(a, b) if not (math.isnan(x) or math.isnan(y))]
    if len(pairs) < 2:
        return 0.0
    ma = sum(p[0] for p in pairs) / len(pairs)
    mb = sum(p[1] for p in pairs) / len(pairs)
    sab = sum((p[0] - ma) * (p[1] - mb) for p in pairs)
    saa = sum((p[0] - ma) ** 2 for p in pairs)
    sbb = sum((p[1] - mb) ** 2 for p in pairs)
    return sab / math.sqrt(saa * sbb) if saa > 0 and sbb > 0 else 0.0


def gyro_about_axis(columns, sensor, omega):
    """Sensor's gyro component along the rotation axis, signed like omega."""
    best = None
    for axis in "xyz":
        name = "gyro_{}_{}".format(sensor, axis)
        if name not in columns:
            continue
        r = correlation(columns[name], omega) if omega else 0.0
        if best is None or abs(r) > abs(best[1]):
            best = (axis, r)
    if best is None:
        return None, None
    axis, r = best
    sign = -1.0 if r < 0 else 1.0
    values = [sign * v for v in columns["gyro_{}_{}".format(sensor, axis)]]
    return values, "gyro {} ({}{})".format(sensor, "-" if sign < 0 else "", axis)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("-o", "--output", required=True, help="OUT.svg or OUT.png")
    parser.add_argument("--title", default=None)
    args = parser.parse_args()

    extension = os.path.splitext(args.output)[1].lower()
    if extension not in (".svg", ".png"):
        fail("{}: the output must end in .svg or .png".format(args.output))

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        fail("python3-matplotlib is not installed: sudo apt install python3-matplotlib", 3)

    columns = read_columns(args.file)
    if "t_mono_ns" not in columns:
        fail("{}: no t_mono_ns column; expected an estimates CSV (omegactl replay FILE -o "
             "estimates.csv, docs/recording.md)".format(args.file))
    if "omega" not in columns and "omega_c" not in columns and "omega_t" not in columns:
        fail("{}: none of omega, omega_c, omega_t; a recording holds raw pairs: run omegactl "
             "replay {} -o estimates.csv and plot that".format(args.file, args.file))
    t_ns = columns["t_mono_ns"]
    if not t_ns or math.isnan(t_ns[0]):
        fail("{}: no rows".format(args.file))
    t = [(v - t_ns[0]) * 1e-9 for v in t_ns]

    def deg(name):
        return [v * RAD_TO_DEG for v in columns[name]] if name in columns else None

    omega = deg("omega")
    sigma = deg("sigma")
    ref = deg("ref_omega")
    gyro1, gyro1_label = gyro_about_axis(columns, 1, columns.get("omega") or columns.get("omega_c"))
    gyro2, gyro2_label = gyro_about_axis(columns, 2, columns.get("omega") or columns.get("omega_c"))
    gyro1 = [v * RAD_TO_DEG for v in gyro1] if gyro1 else None
    gyro2 = [v * RAD_TO_DEG for v in gyro2] if gyro2 else None

    figure, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(11, 7),
                                         gridspec_kw={"height_ratios": [3, 2]})
    if omega and sigma:
        low = [w - s for w, s in zip(omega, sigma)]
        high = [w + s for w, s in zip(omega, sigma)]
        top.fill_between(t, low, high, color="tab:blue", alpha=0.25, linewidth=0,
                         label="fused ±σ")
    if ref:
        top.plot(t, ref, color="black", linewidth=1.2, label="reference (ref_omega)")
    if gyro1:
        top.plot(t, gyro1, color="tab:green", linewidth=0.8, label=gyro1_label)
    if gyro2:
        top.plot(t, gyro2, color="tab:olive", linewidth=0.8, linestyle="--", label=gyro2_label)
    if "omega_c" in columns:
        top.plot(t, deg("omega_c"), color="tab:orange", linewidth=0.8, label="centripetal ω_c")
    if "omega_t" in columns:
        top.plot(t, deg("omega_t"), color="tab:red", linewidth=0.8, label="tangential ω_t")
    if omega:
        top.plot(t, omega, color="tab:blue", linewidth=1.0, label="fused ω")
    top.set_ylabel("angular rate (deg/s)")
    top.grid(True, alpha=0.3)
    top.legend(loc="upper right", fontsize="small", ncol=2)
    top.set_title(args.title or os.path.basename(args.file))

    reference, reference_name = (ref, "ref_omega") if ref else (gyro1, gyro1_label)
    if reference:
        if omega and sigma:
            bottom.fill_between(t, [-s for s in sigma], sigma, color="tab:blue", alpha=0.25,
                                linewidth=0, label="±σ")
        for name, color, label in (("omega_c", "tab:orange", "centripetal"),
                                   ("omega", "tab:blue", "fused")):
            values = deg(name)
            if values:
                bottom.plot(t, [v - r for v, r in zip(values, reference)], color=color,
                            linewidth=0.8, label="{} − {}".format(label, reference_name))
        if ref and gyro1:
            bottom.plot(t, [g - r for g, r in zip(gyro1, ref)], color="tab:green", linewidth=0.8,
                        label="{} − ref_omega".format(gyro1_label))
        bottom.axhline(0.0, color="black", linewidth=0.6)
        bottom.legend(loc="upper right", fontsize="small", ncol=2)
        bottom.set_ylabel("error (deg/s)")
    else:
        bottom.text(0.5, 0.5, "no reference: neither ref_omega nor gyro columns",
                    ha="center", va="center", transform=bottom.transAxes)
    bottom.set_xlabel("time (s) from t_mono_ns = {:.0f}".format(t_ns[0]))
    bottom.grid(True, alpha=0.3)
    figure.tight_layout()
    try:
        figure.savefig(args.output, dpi=120)
    except OSError as error:
        fail("cannot write {}: {}".format(args.output, error.strerror))
    return 0


if __name__ == "__main__":
    sys.exit(main())
