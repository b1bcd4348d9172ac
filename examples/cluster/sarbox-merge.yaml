# The final step of the study sarbox-shards.yaml ran: joins /shared/study/shard-* into
# /shared/study/merged. Apply it once `job/sarbox-shards` is complete (docs/cluster.md):
#
#   kubectl wait --for=condition=complete --timeout=24h job/sarbox-shards
#   kubectl apply -f examples/cluster/sarbox-merge.yaml
#   kubectl logs job/sarbox-merge          # the tables of the whole study
apiVersion: batch/v1
kind: Job
metadata:
  name: sarbox-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: sarbox:0.1.0
          env:
            - name: SHARDS                # the shards' `completions`
              value: "8"
          command:
            - sh
            - -c
            - exec sh /opt/sarbox/merge-shards.sh "$SHARDS" /shared/study
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {cpu: "1", memory: 2Gi}
          volumeMounts:
            - name: shared
              mountPath: /shared
      volumes:
        - name: shared
          persistentVolumeClaim:
            claimName: sarbox-shared
