# A sarbox study as a Kubernetes Indexed Job: pod K runs shard K of SHARDS into
# /shared/study/shard-K on a ReadWriteMany volume (docs/cluster.md). The image is the one
# examples/cluster/Dockerfile builds (sarbox and the two scripts of this folder).
#
#   kubectl apply -f examples/cluster/sarbox-shards.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/sarbox-shards
#   kubectl apply -f examples/cluster/sarbox-merge.yaml
#
# SHARDS below must equal `completions`; the experiment and its flags are the `args`.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: sarbox-shared
spec:
  accessModes: ["ReadWriteMany"]      # every shard pod and the merge pod mount it
  # storageClassName: nfs-client      # a class that offers ReadWriteMany (NFS, CephFS, ...)
  resources:
    requests:
      storage: 5Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: sarbox-shards
spec:
  completionMode: Indexed             # pod K gets JOB_COMPLETION_INDEX=K, K = 0..completions-1
  completions: 8                      # N, the number of shards (= SHARDS below)
  parallelism: 8                      # how many shards run at once
  backoffLimitPerIndex: 3             # retries of each shard on its own (Kubernetes >= 1.29)
  template:
    spec:
      restartPolicy: Never            # a failed pod is replaced by a new pod of the same index
      containers:
        - name: shard
          image: sarbox:0.1.0
          env:
            - name: SHARDS
              value: "8"
            - name: SARBOX_JOBS       # threads per shard: one, like the CPU request
              value: "1"
          command:
            - sh
            - -c
            - exec sh /opt/sarbox/shard-task.sh "$JOB_COMPLETION_INDEX" "$SHARDS" /shared/study "$@"
            - shard-task
          args: ["compare", "--sim", "3d", "--seeds", "100", "--no-figures"]
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {cpu: "1", memory: 1Gi}
          volumeMounts:
            - name: shared
              mountPath: /shared
      volumes:
        - name: shared
          persistentVolumeClaim:
            claimName: sarbox-shared
