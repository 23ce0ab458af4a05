"""The README's router deployment, as written, with a router cylrun did not write.

Usage: python fleet.py CYLRUN OUT_DIR

Starts the official eclipse-zenoh router (tools/zenoh_router.py) with robots/zenoh/router.json5
(user/password authentication), the tabletop and A2 agents with agent.json5 (their ACL), both
connected to it; then runs the tabletop and A2 missions at once as `runner` through the router:
each must exit 0 with 5/5 verified; then the mission that spans both platforms
(specs/astm_fleet.yaml) must verify 5/5 on each, one report with a section per platform. Before
that, `cylrun agents` as `observer` lists both; after, an `observer` run must be denied (exit 3).
Exits non-zero on the first failed check.
"""

import json
import os
import subprocess
import sys
import time

from checks import check, free_port

CYLRUN, OUT = sys.argv[1], sys.argv[2]
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def start(args, ready):
    """Starts a process and waits (at most 15 s) for a line starting with `ready`."""
    process = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    deadline = time.time() + 15
    while time.time() < deadline:
        line = process.stdout.readline()
        if line.startswith(ready):
            return process
        if not line and process.poll() is not None:
            break
    check(False, f"{args[0]} printed `{ready}`")


def main():
    router = f"tcp/127.0.0.1:{free_port()}"
    processes = [start([sys.executable, "tools/zenoh_router.py", "robots/zenoh/router.json5", "--listen", router],
                       "router ready")]
    try:
        for platform, scene in [("tabletop", "specs/astm_bottom.yaml"), ("a2", "specs/astm_bottom_a2.yaml")]:
            processes.append(start([CYLRUN, "agent", "--platform", f"robots/platforms/{platform}.yaml",
                                    "--zenoh-config", "robots/zenoh/agent.json5",
                                    "--listen", f"tcp/127.0.0.1:{free_port()}", "--connect", router,
                                    "--camera-scene", scene, "--realtime", "0"], "agent ready"))
        listed = subprocess.run([CYLRUN, "agents", "--connect", router, "--zenoh-config", "robots/zenoh/observer.json5",
                                 "--json"], cwd=ROOT, capture_output=True, text=True, timeout=60)
        check(listed.returncode == 0, f"cylrun agents exits 0 ({listed.returncode}) {listed.stderr.strip()}")
        fleet = {a["platform"]: a.get("info") for a in json.loads(listed.stdout)}
        check(sorted(fleet) == ["a2", "tabletop"], f"cylrun agents lists both platforms ({sorted(fleet)})")
        check(all(i and i["driver"] == "simulated" and i["protocol"] == 1 for i in fleet.values()),
              "each says its driver and protocol, to an observer too (the ACL lets anyone ask `info`)")
        runs = {}
        for name, spec in [("tabletop", "specs/astm_bottom.yaml"), ("a2", "specs/astm_bottom_a2.yaml")]:
            out = os.path.join(OUT, name)
            runs[name] = (out, subprocess.Popen([CYLRUN, spec, "--zenoh-config", "robots/zenoh/runner.json5",
                                                 "--connect", router, "--out", out], cwd=ROOT,
                                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
        for name, (out, run) in runs.items():
            _, err = run.communicate(timeout=300)
            tail = "" if run.returncode == 0 else f": {err.strip()[-2000:]}"
            check(run.returncode == 0, f"the {name} mission through the router exits 0 ({run.returncode}){tail}")
            with open(os.path.join(out, "report.json")) as f:
                summary = json.load(f)["summary"]
            check(summary["succeeded"] == 5, f"the {name} mission verifies 5/5 ({summary['succeeded']})")
        out = os.path.join(OUT, "fleet")
        both = subprocess.run([CYLRUN, "specs/astm_fleet.yaml", "--zenoh-config", "robots/zenoh/runner.json5",
                               "--connect", router, "--out", out], cwd=ROOT, capture_output=True, text=True,
                              timeout=300)
        tail = "" if both.returncode == 0 else f": {both.stderr.strip()[-2000:]}"
        check(both.returncode == 0, f"the two-platform mission exits 0 ({both.returncode}){tail}")
        with open(os.path.join(out, "report.json")) as f:
            sections = {p["platform"]: p["report"]["summary"]["succeeded"] for p in json.load(f)["platforms"]}
        check(sections == {"tabletop": 5, "a2": 5}, f"one report, a section per platform, 5/5 each ({sections})")
        observer = subprocess.run([CYLRUN, "specs/astm_bottom.yaml", "--zenoh-config", "robots/zenoh/observer.json5",
                                   "--connect", router, "--out", os.path.join(OUT, "observer")], cwd=ROOT,
                                  capture_output=True, text=True, timeout=300)
        check(observer.returncode == 3, f"the observer's mission is denied by the agent's ACL (exit {observer.returncode})")
    finally:
        for process in reversed(processes):
            process.terminate()
            process.wait(timeout=10)


if __name__ == "__main__":
    main()
