# One Throng room as an Agones GameServer (docs/operations.md, "Kubernetes and Agones").
#   kubectl apply -f deploy/k8s/throng-agones-scripts.yaml -f deploy/k8s/gameserver.yaml
#   kubectl get gs -l throng.example/scene=plaza     # ADDRESS and PORT once Ready
# The image is deploy/docker/Dockerfile's, pushed where the cluster pulls from.
apiVersion: agones.dev/v1
kind: GameServer
metadata:
  generateName: throng-plaza-
  labels:
    throng.example/scene: plaza
spec:
  ports:
    - name: game
      # Passthrough: container port = the node port Agones picked (see start-server.sh).
      portPolicy: Passthrough
      protocol: TCPUDP
      container: throng-server
  health:
    # bridge.sh pings every 2 s while /health is 200.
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
            # docs/operations.md "Sizing": 2,000 agents tick in about 1.4 ms on one core.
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
