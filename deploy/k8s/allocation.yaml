# A lobby's request for a room: the first Ready GameServer of the plaza Fleet becomes Allocated
# (Agones no longer scales it down) and the answer carries its address and port.
#   kubectl create -f deploy/k8s/allocation.yaml -o jsonpath='{.status.address}:{.status.ports[0].port}'
# Players and spectators then connect to ADDRESS:PORT (TCP, then UDP to the same port).
apiVersion: allocation.agones.dev/v1
kind: GameServerAllocation
spec:
  selectors:
    - matchLabels:
        agones.dev/fleet: throng-plaza
        throng.example/scene: plaza
  metadata:
    labels:
      throng.example/room: foyer
