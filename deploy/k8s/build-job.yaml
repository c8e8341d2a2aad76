# graspdb catalogue build as a Kubernetes indexed Job: pod I of N runs
# `graspdb build --shard I/N` (JOB_COMPLETION_INDEX is I) into its own shard store on a shared
# volume; merge-job.yaml merges them once this Job has completed:
#   kubectl apply -f deploy/k8s/build-job.yaml
#   kubectl wait --for=condition=complete job/graspdb-build --timeout=3h
#   kubectl apply -f deploy/k8s/merge-job.yaml
# The image is the repository's Dockerfile (`docker build -t registry.example/graspdb .`).
# Keep `completions` and the `/4` of --shard equal. A pod killed mid-build is safe to retry
# (backoffLimit): a store generation becomes visible only when complete.
apiVersion: batch/v1
kind: Job
metadata:
  name: graspdb-build
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 4
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: build
          image: registry.example/graspdb:latest
          resources:
            requests: { cpu: "2", memory: 8Gi }
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec graspdb build
              --store /data/stores/shard-${JOB_COMPLETION_INDEX}
              --objects /data/meshes
              --hand /data/hands/sah.toml
              --jobs 2
              --checkpoint-every 16
              --shard ${JOB_COMPLETION_INDEX}/4
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: graspdb-data }
