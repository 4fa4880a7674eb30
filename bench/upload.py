"""Benchmark: mission upload rate over loopback UDP, this uploader against MAVSDK's, same peer.

Run: python bench/upload.py [--sizes 100,1000,5000] [--loss 0,0.2] [--cap-s 120] [--json FILE]
     python bench/upload.py --runs 20 --sizes 1000 --loss 0.05,0.1 [--jobs 2]   (seeded success rates)

With ``--runs N`` each (size, loss) is uploaded N times, seeds 0..N-1, the way a user runs it:
``gcs-plan upload FILE.waypoints --port udpout:... --autopilot generic`` (verified by read-back),
(``--timeout 0.2 --retries 20``, a loopback link) and MAVSDK's own uploader through the same relay
and seed; it prints successes out of N and the median items/s (upload and read-back, process start
and discovery included).

The peer is MAVSDK's MissionRawServer (the autopilot side shipped in the mavsdk wheel). Between
uploader and server sits a loopback relay that drops each datagram with the given probability in
each direction. For each size and loss it prints items/s for both uploaders, measured in the same
run, and their ratio; a run that does not finish within --cap-s seconds, or fails, is reported so.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs_planner.mavlink.link import Link  # noqa: E402
from gcs_planner.mavlink.protocol import Timing, Upload  # noqa: E402
from gcs_planner.mavlink.session import run_transfer  # noqa: E402
from gcs_planner.mission.items import Cmd, item  # noqa: E402
from tests.mavsdk_peer import mavsdk_mission_server, upload_command, wait_for, write_waypoints  # noqa: E402
from tests.udp_relay import LossyRelay  # noqa: E402


def _items(n: int) -> list:
    # exactly one item marked current: MAVSDK's uploader refuses anything else (CURRENT_INVALID)
    return [
        item(k, Cmd.NAV_WAYPOINT, x=473977420 + 10 * k, y=85455940 + 7 * k, z=3.0, current=int(k == 0))
        for k in range(n)
    ]


def ours(port: int, n: int, cap_s: float) -> dict:
    items = _items(n)
    with Link(f"udpout:127.0.0.1:{port}") as link:
        v = link.find_vehicle(5.0, system=1)
        t0 = time.perf_counter()
        up = Upload(items, 0, Timing(0.25, max(5, int(cap_s / 0.25))))
        try:
            run_transfer(link, up, v)
        except Exception as exc:  # reported, not raised: a benchmark row
            return {"ok": False, "error": str(exc), "seconds": time.perf_counter() - t0}
        return {"ok": True, "seconds": time.perf_counter() - t0}


def theirs(port: int, n: int, cap_s: float) -> dict:
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionItem, MissionRaw

    gcs = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    gcs.add_any_connection(f"udpout://127.0.0.1:{port}")
    try:
        system = gcs.first_autopilot(5.0)
        if system is None:
            return {"ok": False, "error": "MAVSDK found no autopilot", "seconds": 0.0}
        raw = MissionRaw(system)
        items = [MissionItem(*i.wire()) for i in _items(n)]
        result: dict = {}

        def run() -> None:
            try:
                raw.upload_mission(items)
                result["ok"] = True
            except Exception as exc:
                result["error"] = str(exc).split(";")[0]

        t0 = time.perf_counter()
        th = threading.Thread(target=run, daemon=True)
        th.start()
        th.join(cap_s)
        seconds = time.perf_counter() - t0
        if th.is_alive():
            raw.cancel_mission_upload()
            return {"ok": False, "error": f"not done after {cap_s:g} s", "seconds": seconds}
        return {"ok": "ok" in result, "error": result.get("error"), "seconds": seconds}
    finally:
        gcs.destroy()


def measure(which: str, n: int, loss: float, cap_s: float, seed: int) -> dict:
    with mavsdk_mission_server() as (port, incoming), LossyRelay(port, loss, seed) as relay:
        r = (ours if which == "ours" else theirs)(relay.port, n, cap_s)
        if r["ok"]:
            arrived = wait_for(lambda: incoming, 5.0)
            r["ok"] = arrived and len(incoming[-1][1]) == n
            if not r["ok"]:
                r["error"] = "the server did not receive the whole mission"
        r["items_per_s"] = n / r["seconds"] if r["ok"] and r["seconds"] > 0 else None
        return r


def cli_run(n: int, loss: float, seed: int, cap_s: float, workdir: Path, timeout_s: float = 0.2) -> dict:
    """One ``gcs-plan upload`` of n items through a lossy relay to MAVSDK's server, verified by read-back."""
    import subprocess

    wp = workdir / f"m{n}.waypoints"
    if not wp.exists():
        write_waypoints(wp, n)
    with mavsdk_mission_server() as (port, incoming), LossyRelay(port, loss, seed) as relay:
        t0 = time.perf_counter()
        r = subprocess.run(
            upload_command(wp, relay.port, timeout_s=timeout_s, retries=20),
            capture_output=True,
            text=True,
            timeout=cap_s,
            cwd=Path(__file__).resolve().parents[1],
        )
        seconds = time.perf_counter() - t0
    out = json.loads(r.stdout.strip().splitlines()[-1]) if r.stdout.strip() else {}
    ok = r.returncode == 0 and out.get("verified") is True
    return {
        "ok": ok,
        "seconds": seconds,
        "items_per_s": n / seconds if ok else None,
        "error": None if ok else (out.get("error") or r.stderr.strip()[-200:]),
    }


def runs(args: argparse.Namespace) -> None:
    import tempfile
    from concurrent.futures import ThreadPoolExecutor

    workdir = Path(tempfile.mkdtemp(prefix="bench-upload-"))
    rows = []
    print(f"{'items':>6} {'loss':>5} {'ours verified':>14} {'ours items/s':>13} {'MAVSDK ok':>10}")
    for loss in (float(x) for x in args.loss.split(",")):
        for n in (int(x) for x in args.sizes.split(",")):
            with ThreadPoolExecutor(args.jobs) as pool:
                mine = list(
                    pool.map(
                        functools.partial(
                            cli_run, n, loss, cap_s=args.cap_s, workdir=workdir, timeout_s=args.cli_timeout
                        ),
                        range(args.runs),
                    )
                )
            theirs_ = [
                measure("mavsdk", n, loss, args.mavsdk_cap_s, s)
                for s in range(args.runs if args.mavsdk_runs is None else args.mavsdk_runs)
            ]
            good = [r["items_per_s"] for r in mine if r["ok"]]
            median = sorted(good)[len(good) // 2] if good else None
            print(
                f"{n:>6} {loss:>5.2f} {sum(r['ok'] for r in mine):>9}/{args.runs:<4} "
                f"{(f'{median:.0f}' if median else '-'):>13} "
                f"{(str(sum(r['ok'] for r in theirs_)) + '/' + str(len(theirs_)) if theirs_ else '-'):>10}"
            )
            rows.append(
                {
                    "items": n,
                    "loss": loss,
                    "runs": args.runs,
                    "ours": mine,
                    "mavsdk": theirs_,
                    "ours_verified": sum(r["ok"] for r in mine),
                    "ours_median_items_per_s": median,
                }
            )
    text = json.dumps({"benchmark": "upload-runs", "rows": rows}, indent=1)
    if args.json:
        Path(args.json).write_text(text + "\n")
    print(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, help="seeded CLI runs per (size, loss): success rates")
    ap.add_argument("--jobs", type=int, default=2, help="parallel runs with --runs")
    ap.add_argument("--cli-timeout", type=float, default=0.2, help="with --runs: gcs-plan upload --timeout (s)")
    ap.add_argument(
        "--mavsdk-runs", type=int, help="with --runs: seeds for MAVSDK's uploader (default: --runs; 0 skips)"
    )
    ap.add_argument("--mavsdk-cap-s", type=float, default=120.0, help="give up on a MAVSDK run after this")
    ap.add_argument("--sizes", default="100,1000,5000")
    ap.add_argument("--loss", default="0,0.2")
    ap.add_argument("--cap-s", type=float, default=120.0, help="give up on a run after this many seconds")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args()
    if args.runs:
        return runs(args)
    rows = []
    print(f"{'items':>6} {'loss':>5} {'ours items/s':>13} {'MAVSDK items/s':>15} {'ratio':>7}")
    for loss in (float(x) for x in args.loss.split(",")):
        for n in (int(x) for x in args.sizes.split(",")):
            a = measure("ours", n, loss, args.cap_s, args.seed)
            b = measure("mavsdk", n, loss, args.cap_s, args.seed)
            ratio = a["items_per_s"] / b["items_per_s"] if a["items_per_s"] and b["items_per_s"] else None

            def cell(r: dict) -> str:
                return f"{r['items_per_s']:.0f}" if r["items_per_s"] else "failed"

            ratio_text = "-" if ratio is None else f"{ratio:.2f}"
            print(
                f"{n:>6} {loss:>5.2f} {cell(a):>13} {cell(b):>15} {ratio_text:>7}"
                + ("" if b["ok"] else f"   MAVSDK: {b.get('error')}")
                + ("" if a["ok"] else f"   ours: {a.get('error')}")
            )
            rows.append({"items": n, "loss": loss, "ours": a, "mavsdk": b, "ratio": ratio})
    text = json.dumps({"benchmark": "upload", "rows": rows}, indent=1)
    if args.json:
        Path(args.json).write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
