# KubeRay RayJob: one meta-training run of atla-ms on Kubernetes.
#   kubectl apply -f cluster/rayjob.yaml
apiVersion: ray.io/v1
kind: RayJob
metadata:
  name: atla-ms-push-atla
spec:
  entrypoint: >-
    atla-ms train --task push --method atla --obs state --iterations 1000
    --episodes-per-collect 20 --rollout-workers 20 --worker-resources rollout 1
    --learner-resources learner 1 --run-dir /data/runs/push-atla
  runtimeEnvYAML: |
    env_vars:
      OMP_NUM_THREADS: "1"
  shutdownAfterJobFinishes: true
  rayClusterSpec:
    headGroupSpec:
      rayStartParams: {dashboard-host: "127.0.0.1", resources: '"{\"learner\": 1}"'}
      template:
        spec:
          containers:
            - name: ray-head
              image: atla-ms:latest   # built from cluster/Dockerfile (docs/scaling.md)
              resources: {limits: {cpu: "4", memory: 16Gi}}
              volumeMounts: [{name: runs, mountPath: /data/runs}]
          volumes: [{name: runs, persistentVolumeClaim: {claimName: atla-ms-runs}}]
    workerGroupSpecs:
      - groupName: rollout
        replicas: 2
        rayStartParams: {resources: '"{\"rollout\": 10}"'}
        template:
          spec:
            containers:
              - name: ray-worker
                image: atla-ms:latest
                resources: {limits: {cpu: "10", memory: 24Gi}}
