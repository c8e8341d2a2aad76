# Merges the 4 shard stores of build-job.yaml into /data/stores/grasps. Apply it once the
# build Job has completed (see build-job.yaml).
apiVersion: batch/v1
kind: Job
metadata:
  name: graspdb-merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example/graspdb:latest
          command: ["graspdb"]
          args:
            - merge
            - --into
            - /data/stores/grasps
            - /data/stores/shard-0
            - /data/stores/shard-1
            - /data/stores/shard-2
            - /data/stores/shard-3
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: graspdb-data }
