#!/usr/bin/env python3
"""deploy/k8s: every manifest parses (PyYAML) and holds what docs/operations.md relies on; the
ConfigMap's scripts parse (bash -n, sh -n); start-server.sh, run against a fake Agones SDK on
loopback, starts the real throng-server on the port the SDK names (Passthrough: the port the
Welcome will advertise). Usage: manifests_test.py SOURCE_DIR THRONG_SERVER. Exit 77 (skipped)
without PyYAML (python3-yaml)."""
import http.server
import json
import os
import pathlib
import socket
import subprocess
import sys
import tempfile
import threading

try:
    import yaml
except ImportError:
    print("SKIP: PyYAML not found (python3-yaml)")
    sys.exit(77)

source, server_bin = pathlib.Path(sys.argv[1]), os.path.abspath(sys.argv[2])
k8s = source / "deploy" / "k8s"


def fail(message):
    print("FAIL:", message, file=sys.stderr)
    sys.exit(1)


docs = {}
for path in sorted(k8s.glob("*.yaml")):
    loaded = list(yaml.safe_load_all(path.read_text()))
    if len(loaded) != 1 or not isinstance(loaded[0], dict):
        fail(f"{path.name}: expected one manifest")
    docs[loaded[0]["kind"]] = loaded[0]
for kind in ("ConfigMap", "GameServer", "Fleet", "GameServerAllocation"):
    if kind not in docs:
        fail(f"no {kind} manifest in deploy/k8s")

scripts = docs["ConfigMap"]["data"]
config_map = docs["ConfigMap"]["metadata"]["name"]


def check_game_server_spec(where, spec):
    ports = spec["ports"]
    if [(p["portPolicy"], p["protocol"]) for p in ports] != [("Passthrough", "TCPUDP")]:
        fail(f"{where}: one Passthrough TCPUDP port expected (the Welcome names the bound port)")
    pod = spec["template"]["spec"]
    names = [c["name"] for c in pod["containers"]]
    if ports[0].get("container") not in names:
        fail(f"{where}: the port's container is not in the pod")
    server = next(c for c in pod["containers"] if c["name"] == ports[0]["container"])
    if server["livenessProbe"]["httpGet"]["path"] != "/health":
        fail(f"{where}: the liveness probe is not /health")
    volumes = {v["name"]: v for v in pod["volumes"]}
    for c in pod["containers"]:
        for mount in c.get("volumeMounts", []):
            if volumes[mount["name"]]["configMap"]["name"] != config_map:
                fail(f"{where}: {c['name']} mounts another ConfigMap")
        script = pathlib.PurePath(c["command"][-1]).name
        if script not in scripts:
            fail(f"{where}: {c['name']} runs {script}, which the ConfigMap lacks")
    if spec["health"]["periodSeconds"] < 3:
        fail(f"{where}: health period shorter than bridge.sh's 2 s pings")


check_game_server_spec("gameserver.yaml", docs["GameServer"]["spec"])
check_game_server_spec("fleet.yaml", docs["Fleet"]["spec"]["template"]["spec"])
fleet_name = docs["Fleet"]["metadata"]["name"]
selector = docs["GameServerAllocation"]["spec"]["selectors"][0]["matchLabels"]
if selector.get("agones.dev/fleet") != fleet_name:
    fail("the allocation does not select the Fleet")

for name, text in scripts.items():
    shell = "bash" if text.startswith("#!/bin/bash") else "sh"
    if subprocess.run([shell, "-n"], input=text, text=True).returncode != 0:
        fail(f"{name} does not parse ({shell} -n)")


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


game_port = free_port()


class FakeSdk(http.server.BaseHTTPRequestHandler):
    """GET /gameserver as the Agones SDK's REST gateway answers it (status.ports)."""

    def do_GET(self):
        if self.path != "/gameserver":
            self.send_error(404)
            return
        body = json.dumps({"object_meta": {"name": "throng-plaza-x"},
                           "status": {"state": "Scheduled", "address": "10.0.0.5",
                                      "ports": [{"name": "game", "port": game_port}]}},
                          indent=1).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


sdk = http.server.HTTPServer(("127.0.0.1", 0), FakeSdk)
threading.Thread(target=sdk.serve_forever, daemon=True).start()
with tempfile.TemporaryDirectory() as tmp:
    script = pathlib.Path(tmp) / "start-server.sh"
    script.write_text(scripts["start-server.sh"])
    env = dict(os.environ, AGONES_SDK_HTTP_PORT=str(sdk.server_address[1]),
               THRONG_SERVER_BIN=server_bin, THRONG_BIND="127.0.0.1", THRONG_HTTP_PORT="0")
    run = subprocess.run(["bash", str(script), "--no-vision", "--seconds", "1"], env=env, cwd=tmp,
                         capture_output=True, text=True, timeout=60)
sdk.shutdown()
log = run.stdout + run.stderr
if run.returncode != 0:
    fail(f"start-server.sh exited {run.returncode}:\n{log}")
if f"listening on 127.0.0.1:{game_port} (tcp+udp)" not in log:
    fail(f"the server is not on the SDK's port {game_port}:\n{log}")
print(f"manifests ok: {', '.join(sorted(docs))}; start-server.sh started the server on {game_port}")
