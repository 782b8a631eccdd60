# N Throng rooms of one scene as an Agones Fleet (docs/operations.md, "Kubernetes and Agones").
#   kubectl apply -f deploy/k8s/throng-agones-scripts.yaml -f deploy/k8s/fleet.yaml
#   kubectl scale fleet throng-plaza --replicas=5
#   kubectl create -f deploy/k8s/allocation.yaml -o yaml    # a Ready room becomes Allocated
# One Fleet per scene (or venue): its label is what the lobby selects rooms by.
apiVersion: agones.dev/v1
kind: Fleet
metadata:
  name: throng-plaza
  labels:
    throng.example/scene: plaza
spec:
  replicas: 3
  # Allocated rooms are never scaled down; Packed fills nodes before it spreads.
  scheduling: Packed
  template:
    metadata:
      labels:
        throng.example/scene: plaza
    spec:
      ports:
        - name: game
          portPolicy: Passthrough
          protocol: TCPUDP
          container: throng-server
      health:
        initialDelaySeconds: 20
        periodSeconds: 5
        failureThreshold: 3
      template:
        metadata:
          labels:
            throng.example/scene: plaza
        spec:
          containers:
            - name: throng-server
              image: throng-server:0.1.0
              command: ["/bin/bash", "/opt/throng-agones/start-server.sh"]
              args: ["--scene", "scenes/plaza.json", "--no-vision"]
              resources:
                requests: {cpu: "1", memory: 256Mi}
                limits: {cpu: "2", memory: 1Gi}
              livenessProbe:
                httpGet: {path: /health, port: 9100}
                initialDelaySeconds: 20
                periodSeconds: 10
              volumeMounts:
                - {name: scripts, mountPath: /opt/throng-agones, readOnly: true}
            - name: agones-bridge
              image: curlimages/curl:8.8.0
              command: ["/bin/sh", "/opt/throng-agones/bridge.sh"]
              resources:
                requests: {cpu: 10m, memory: 16Mi}
                limits: {cpu: 50m, memory: 32Mi}
              volumeMounts:
                - {name: scripts, mountPath: /opt/throng-agones, readOnly: true}
          volumes:
            - name: scripts
              configMap: {name: throng-agones-scripts}
