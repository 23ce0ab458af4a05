"""A Zenoh router from the official eclipse-zenoh Python package, for machines without zenohd.

Usage: python tools/zenoh_router.py [CONFIG.json5] [--listen ENDPOINT]

Opens a session in `router` mode with the configuration file (default: none), listening where
`--listen` says (default: the file's endpoints, else tcp/0.0.0.0:7447), prints `router ready`
and serves until stopped. Install the client with `pip install eclipse-zenoh==1.10.2`.
"""

import argparse
import json
import signal
import threading

import zenoh


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", nargs="?", help="a Zenoh configuration file (JSON5)")
    parser.add_argument("--listen", action="append", default=[], help="endpoint to listen on")
    args = parser.parse_args()
    zenoh.init_log_from_env_or("error")
    config = zenoh.Config.from_file(args.config) if args.config else zenoh.Config()
    config.insert_json5("mode", '"router"')
    if args.listen or not args.config:
        config.insert_json5("listen/endpoints", json.dumps(args.listen or ["tcp/0.0.0.0:7447"]))
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    with zenoh.open(config):
        print("router ready", flush=True)
        stop.wait()


if __name__ == "__main__":
    main()
