#!/usr/bin/env python3
"""The relay headline on a simulated mission's own products (docs/benchmarks.md, relay/README.md).

  docs/bench/relay/headline.py BUILD PRODUCTS_DIR OUT_DIR [--label NAME]

PRODUCTS_DIR is what `speleo-bench evaluate --mission M --products PRODUCTS_DIR` wrote (one
`offered_s,class,robot_id,bytes` file per method and resolution). Each file goes through
`speleo-relay des` with docs/bench/relay/headline-0.25.yaml (the 0.25 Mbit/s cave -> surface hop alone, DDS
framing) and headline-chain.yaml (the paper's whole chain to Earth); prints and writes OUT_DIR/headline.json:
per method the bytes, the paper's arithmetic (8 bytes / 0.25 Mbit/s), the time the last byte reached the end
of the chain (mission time, the flight starting at 0) and each hop's goodput while busy.
"""
import json
import pathlib
import subprocess
import sys
import time

def main():
    args = sys.argv[1:]
    label = None
    if "--label" in args:
        i = args.index("--label")
        label = args[i + 1]
        del args[i:i + 2]
    build, products, out = (pathlib.Path(a) for a in args)
    here = pathlib.Path(__file__).resolve().parent
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for f in sorted(products.glob("*.csv")):
        method = f.stem
        head = f.read_text().splitlines()[0]
        row = {"method": method, "products": head}
        for cfg in ("headline-0.25", "headline-chain"):
            d = out / f"{cfg}-{method}"
            r = subprocess.run([str(build / "relay" / "speleo-relay"), "des", str(here / f"{cfg}.yaml"),
                                "--products", str(f), "--output", str(d)],
                               check=True, capture_output=True, text=True)
            line = json.loads(r.stdout.strip().splitlines()[-1])
            summary = json.loads((d / "relay" / "summary.json").read_text())
            row["bytes"] = line["bytes_offered"]
            row["paper_arithmetic_s"] = 8.0 * line["bytes_offered"] / 250e3
            row[cfg] = {
                "delivered": line["bytes_delivered"],
                "time_to_end_s": line["last_delivery_s"],
                "hops": [{"name": h["name"], "wire_bytes": h["wire_bytes"], "goodput_busy": h["goodput_busy"]}
                         for h in summary["hops"]],
            }
        results.append(row)
    doc = {"date_utc": time.strftime("%a %b %d %H:%M:%S UTC %Y", time.gmtime()),
           "label": label or str(products),
           "command": "speleo-relay des docs/bench/relay/<config>.yaml --products <products>/<method>.csv "
                      "--output DIR",
           "results": results}
    (out / "headline.json").write_text(json.dumps(doc, indent=2) + "\n")
    print(json.dumps(doc, indent=2))

if __name__ == "__main__":
    main()
