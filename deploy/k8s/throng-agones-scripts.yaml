# The two small scripts a Throng room needs under Agones (docs/operations.md, "Kubernetes and
# Agones"). Apply once per namespace: kubectl apply -f deploy/k8s/throng-agones-scripts.yaml
#
# start-server.sh runs in the throng-server container. The port policy is Passthrough: Agones
# picks a node port and makes the container port the same number, so the UDP port the server
# names in its Welcome (the port it bound) is the one clients can reach through the node. The
# script asks the Agones SDK (REST, on localhost) which port that is, then starts the server on it.
#
# bridge.sh runs in a sidecar: it tells Agones the room is Ready once /health answers 200, and
# forwards the server's health (200 = ok or degraded; 503 = stalled) as Agones health pings, so a
# stalled room becomes Unhealthy and is replaced. The server's image has no curl; the sidecar has.
apiVersion: v1
kind: ConfigMap
metadata:
  name: throng-agones-scripts
data:
  start-server.sh: |
    #!/bin/bash
    # Bounded wait for the SDK server (it may start after us), then GET /gameserver.
    set -euo pipefail
    sdk_port="${AGONES_SDK_HTTP_PORT:-9358}"
    for attempt in $(seq 1 60); do
      if exec 3<>"/dev/tcp/127.0.0.1/${sdk_port}"; then
        printf 'GET /gameserver HTTP/1.0\r\nHost: localhost\r\n\r\n' >&3
        body="$(cat <&3)"
        exec 3<&-
        # The GameServer's status.ports: one port (TCPUDP), the same number for TCP and UDP.
        port="$(printf '%s' "$body" | tr -d ' \n' | sed -n 's/.*"ports":\[{[^]]*"port":\([0-9][0-9]*\).*/\1/p')"
        if [ -n "$port" ]; then break; fi
      fi
      sleep 1
    done
    if [ -z "${port:-}" ]; then echo "start-server: no port from the Agones SDK" >&2; exit 1; fi
    echo "start-server: game port ${port} (TCP and UDP)" >&2
    # The defaults are the pod's; tests/deploy runs this script against a fake SDK on loopback.
    exec "${THRONG_SERVER_BIN:-/usr/bin/throng-server}" --bind "${THRONG_BIND:-0.0.0.0}" \
      --port "${port}" --http "${THRONG_HTTP_PORT:-9100}" --http-bind "${THRONG_BIND:-0.0.0.0}" "$@"
  bridge.sh: |
    #!/bin/sh
    # Ready once the room serves, then one health ping per healthy /health answer.
    sdk="http://127.0.0.1:${AGONES_SDK_HTTP_PORT:-9358}"
    health="http://127.0.0.1:9100/health"
    trap 'exit 0' TERM INT
    until curl -fsS -o /dev/null --max-time 2 "$health"; do sleep 1; done
    until curl -fsS -o /dev/null --max-time 2 -X POST -H 'Content-Type: application/json' \
          -d '{}' "$sdk/ready"; do sleep 1; done
    echo "bridge: room ready" >&2
    while true; do
      if curl -fsS -o /dev/null --max-time 2 "$health"; then
        curl -fsS -o /dev/null --max-time 2 -X POST -H 'Content-Type: application/json' \
          -d '{}' "$sdk/health" || true
      fi
      sleep 2 & wait $!
    done
