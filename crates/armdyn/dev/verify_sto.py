#!/usr/bin/env python3
"""Reads the `.sto` that `armdyn analyze` writes with OpenSim itself and records what OpenSim
sees, for crates/armdyn/tests/it/opensim_sto.rs (which runs without Python).

The fixture (sto_fixture/dynamic.sto and dynamic.csv) is armdyn's output for the virtual-lab
trial sto_fixture/synth.toml; the Rust test regenerates it and checks it is byte-identical.
Regenerate everything with:

    export CARGO_TARGET_DIR=/work/target-sto
    cargo build --release -p armdyn-cli
    B=$CARGO_TARGET_DIR/release/armdyn; F=crates/armdyn/dev/sto_fixture
    $B synth --config $F/synth.toml --out /tmp/sto-synth
    $B analyze --subject /tmp/sto-synth/subject.toml --static /tmp/sto-synth/static.c3d \
        /tmp/sto-synth/dynamic.c3d --out /tmp/sto-out
    cp /tmp/sto-out/dynamic.sto /tmp/sto-out/dynamic.csv $F/
    python3 -m venv /tmp/osim && /tmp/osim/bin/pip install opensim
    /tmp/osim/bin/python crates/armdyn/dev/verify_sto.py

Writes verify_sto.json beside this script. Values are recorded as strings (Python's shortest
round-trip repr, "NaN" for NaN) so that the Rust side compares them exactly.

Column indices in the JSON are the file's: 0 is `time`, 1.. the data columns. Rows are 0-based
data rows. For each API the script records what it reports (row and column counts, labels,
time vector, sampled cells, NaN cells) and compares the whole matrix against the STO text
parsed by Python and against the CSV.
"""
import csv
import hashlib
import json
import math
import os
import platform
import sys
import tempfile

import numpy as np
import opensim as osim

osim.Logger.removeFileSink()  # no opensim.log in the working directory

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURE = os.path.join(HERE, "sto_fixture")
STO = os.path.join(FIXTURE, "dynamic.sto")
CSV = os.path.join(FIXTURE, "dynamic.csv")
OUT = os.path.join(HERE, "verify_sto.json")

# Sampled rows: first, last, the rows around the gap (20-34 empty in the shoulder, elbow and
# wrist loads and elbow/wrist angles) and a few in between.
SAMPLE_ROWS = [0, 1, 10, 19, 20, 21, 27, 34, 35, 42, 50]


def s(v):
    """Exact text of a double ("NaN" for NaN)."""
    v = float(v)
    return "NaN" if math.isnan(v) else repr(v)


def parse_sto_text(path):
    """The STO as plain text: header dict, labels, matrix (rows x columns, time first)."""
    with open(path) as f:
        lines = f.read().split("\n")
    end = lines.index("endheader")
    header = {"name": lines[0]}
    for line in lines[1:end]:
        k, _, v = line.partition("=")
        header[k] = v
    labels = lines[end + 1].split("\t")
    rows = [[float(x) for x in line.split("\t")] for line in lines[end + 2:] if line]
    return header, labels, np.array(rows)


def parse_csv(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        labels = next(r)
        rows = [[float(x) if x != "" else math.nan for x in row] for row in r]
    return labels, np.array(rows)


def compare(ref, got):
    """Max |difference| over cells finite in both, and whether the NaN masks agree."""
    if ref.shape != got.shape:
        return {"same_shape": False, "shape_ref": list(ref.shape), "shape_got": list(got.shape)}
    both = ~np.isnan(ref) & ~np.isnan(got)
    return {
        "same_shape": True,
        "max_abs_diff": float(np.max(np.abs(ref[both] - got[both]))) if both.any() else 0.0,
        "nan_masks_equal": bool(np.array_equal(np.isnan(ref), np.isnan(got))),
        "nan_in_ref_not_got": int(np.sum(np.isnan(ref) & ~np.isnan(got))),
        "nan_in_got_not_ref": int(np.sum(~np.isnan(ref) & np.isnan(got))),
    }


def describe(matrix, labels, n_rows, n_columns, extra):
    """The common record of one API's view. `matrix` has time as its column 0."""
    nan = np.argwhere(np.isnan(matrix))
    samples = []
    for r in SAMPLE_ROWS:
        for c in range(matrix.shape[1]) if r in (20, 27) else range(0, matrix.shape[1], 6):
            if r < matrix.shape[0]:
                samples.append({"row": r, "column": int(c), "value": s(matrix[r, c])})
    d = {
        "n_rows": n_rows,
        "n_columns": n_columns,
        "labels": labels,
        "time": [s(t) for t in matrix[:, 0]],
        "samples": samples,
        "nan_cells": [[int(r), int(c)] for r, c in nan],
    }
    d.update(extra)
    return d


def read_storage(path):
    st = osim.Storage(path)
    labels = [st.getColumnLabels().get(i) for i in range(st.getColumnLabels().getSize())]
    rows = []
    for r in range(st.getSize()):
        sv = st.getStateVector(r)
        data = sv.getData()
        rows.append([sv.getTime()] + [data.get(i) for i in range(data.getSize())])
    matrix = np.array(rows) if rows else np.zeros((0, len(labels)))
    extra = {
        "api": "opensim.Storage(path)",
        "name": st.getName(),
        "in_degrees": bool(st.isInDegrees()),
        "note": "n_columns = getColumnLabels().getSize() (includes time); "
                "n_rows = getSize(); column 0 of each row is StateVector.getTime()",
    }
    return describe(matrix, labels, st.getSize(), len(labels), extra), matrix


def read_table(table, api):
    labels = list(table.getColumnLabels())
    time = np.array(list(table.getIndependentColumn()))
    data = table.getMatrix().to_numpy() if table.getNumRows() else np.zeros((0, len(labels)))
    matrix = np.column_stack([time, data]) if len(time) else np.zeros((0, len(labels) + 1))
    meta = {k: table.getTableMetaDataAsString(k) for k in table.getTableMetaDataKeys()}
    extra = {
        "api": api,
        "metadata": meta,
        "note": "n_columns = getNumColumns() (excludes the independent column time); "
                "labels = getColumnLabels() (without time); column 0 of the recorded "
                "matrix is getIndependentColumn()",
    }
    return describe(matrix, labels, table.getNumRows(), table.getNumColumns(), extra), matrix


def main():
    with open(STO, "rb") as f:
        sto_bytes = f.read()
    header, file_labels, ref = parse_sto_text(STO)
    csv_labels, csv_matrix = parse_csv(CSV)

    storage, st_m = read_storage(STO)
    tst, tst_m = read_table(osim.TimeSeriesTable(STO), "opensim.TimeSeriesTable(path)")
    apis = {"storage": (storage, st_m), "time_series_table": (tst, tst_m)}
    # STOFileAdapter.read is not wrapped in Python (STOFileAdapter has only `write`). The
    # generic FileAdapter.createAdapterFromExtension(path) is the STOFileAdapter (the reader
    # behind TimeSeriesTable(path) and behind Storage for version > 1); its read() gives an
    # AbstractDataTable, whose values Python cannot reach (no downcast), so only its shape,
    # labels and metadata are recorded.
    adapter = osim.FileAdapter.createAdapterFromExtension(STO)
    table = adapter.getDataTable(adapter.read(STO), "table")
    file_adapter = {
        "api": "opensim.FileAdapter.createAdapterFromExtension(path).read(path)['table']",
        "n_rows": table.getNumRows(),
        "n_columns": table.getNumColumns(),
        "labels": list(table.getColumnLabels()),
        "metadata": {k: table.getTableMetaDataAsString(k) for k in table.getTableMetaDataKeys()},
        "note": "AbstractDataTable: values not reachable from Python; "
                "STOFileAdapter.read itself is not wrapped",
    }

    out = {
        "opensim_version": osim.GetVersion(),
        "opensim_version_and_date": osim.GetVersionAndDate(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "fixture": "sto_fixture/dynamic.sto",
        "fixture_sha256": hashlib.sha256(sto_bytes).hexdigest(),
        "file": {
            "header": header,
            "labels": file_labels,
            "n_data_rows": int(ref.shape[0]),
            "n_nan_cells": int(np.isnan(ref).sum()),
            "nan_rows": sorted({int(r) for r in np.argwhere(np.isnan(ref))[:, 0]}),
        },
        "sample_rows": SAMPLE_ROWS,
    }
    for key, (d, m) in apis.items():
        d["vs_sto_text"] = compare(ref, m)
        d["vs_csv"] = compare(csv_matrix, m)
        d["reads_file_exactly"] = bool(
            d["vs_sto_text"].get("same_shape")
            and d["vs_sto_text"]["max_abs_diff"] == 0.0
            and d["vs_sto_text"]["nan_masks_equal"]
        )
        out[key] = d
    out["file_adapter"] = file_adapter
    # Storage's rows compared with the file's first rows (it may read fewer).
    n = min(len(st_m), len(ref))
    bad = [r for r in range(n) if not np.array_equal(st_m[r], ref[r], equal_nan=True)]
    out["storage"]["rows_differing_from_file"] = bad
    out["storage"]["rows_matching_file"] = [r for r in range(n) if r not in bad]
    out["csv_vs_sto_text"] = dict(
        compare(ref, csv_matrix),
        labels_equal_except_time=csv_labels[1:] == file_labels[1:],
        csv_time_label=csv_labels[0],
    )

    # Why armdyn writes `version=2`: the same file with only its header set to `version=1`
    # makes Storage use its legacy `istream >> double` reader, which cannot read NaN (a
    # version above 1 sends it through STOFileAdapter).
    variants = {}
    text = sto_bytes.decode()
    legacy = lambda t: t.replace("\nversion=2\n", "\nversion=1\n", 1)
    for name, edit in [
        ("version=1", legacy),
        ("version=1, nan lower-case", lambda t: legacy(t).replace("\tNaN", "\tnan")),
        ("version=1, NaN rows removed", lambda t: drop_nan_rows(legacy(t))),
    ]:
        with tempfile.TemporaryDirectory() as tmp:
            p = os.path.join(tmp, "dynamic.sto")
            with open(p, "w") as f:
                f.write(edit(text))
            _, _, vref = parse_sto_text(p)
            d, m = read_storage(p)
            variants[name] = {
                "storage_n_rows": d["n_rows"],
                "storage_in_degrees": d["in_degrees"],
                "storage_vs_sto_text": compare(vref, m),
            }
    out["storage_header_variants"] = variants

    with open(OUT, "w") as f:
        json.dump(out, f, indent=1, allow_nan=False)
        f.write("\n")
    for key in apis:
        d = out[key]
        print(f"{key}: {d['n_rows']} rows, {d['n_columns']} columns, "
              f"reads file exactly: {d['reads_file_exactly']}, vs text: {d['vs_sto_text']}")
    print("csv vs sto:", out["csv_vs_sto_text"])
    for k, v in variants.items():
        print("variant", k, v)
    print("wrote", OUT)


def drop_nan_rows(text):
    lines = text.split("\n")
    end = lines.index("endheader")
    body = [l for l in lines[end + 2:] if l and "NaN" not in l]
    head = [f"nRows={len(body)}" if l.startswith("nRows=") else l for l in lines[:end + 2]]
    return "\n".join(head + body) + "\n"


if __name__ == "__main__":
    main()
