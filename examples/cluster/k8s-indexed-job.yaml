# A Monte Carlo as a Kubernetes Indexed Job (docs/monte-carlo.md, "Shards and merge").
#
# Pod i of `stewart-mc-shards` (JOB_COMPLETION_INDEX = i, 0-based) runs shard K = i + 1 of
# N = SHARDS into /results/shard-K; `stewart-mc-merge` waits until every shard has written its
# shard.toml (which a shard writes last, once its draws are done), then writes the whole run's
# montecarlo.csv, montecarlo.md and figures into /results/merged, byte for byte those of
# `stewart experiment --config CONFIG`. tests/shards.rs runs these two commands as they are.
#
# Needs: an image with `stewart` on its PATH and the experiment with its .fis files (here the
# repository's configs/ at /stewart/configs), and a ReadWriteMany volume claim
# `stewart-results`, fresh for each study (the merge counts the shard.toml files there).
# Keep SHARDS equal to `completions` in both Jobs.
#
#   kubectl apply -f examples/cluster/k8s-indexed-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/stewart-mc-merge
apiVersion: batch/v1
kind: Job
metadata:
  name: stewart-mc-shards
spec:
  completionMode: Indexed
  completions: 10
  parallelism: 10
  backoffLimitPerIndex: 2 # a failed shard is retried on its own (Kubernetes >= 1.29)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: stewart:latest
          env:
            - name: SHARDS
              value: "10"
            - name: CONFIG
              value: /stewart/configs/realistic-experiment.toml
            - name: RAYON_NUM_THREADS
              value: "4"
          command: ["sh", "-c"]
          args:
            - stewart experiment --config "$CONFIG" --out "/results/shard-$((JOB_COMPLETION_INDEX + 1))" --shard "$((JOB_COMPLETION_INDEX + 1))/$SHARDS"
          resources:
            requests:
              cpu: "4"
              memory: 256Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: stewart-results
---
apiVersion: batch/v1
kind: Job
metadata:
  name: stewart-mc-merge
spec:
  backoffLimit: 2
  activeDeadlineSeconds: 86400
  template:
    spec:
      restartPolicy: Never
      initContainers:
        - name: wait-for-shards
          image: stewart:latest
          env:
            - name: SHARDS
              value: "10"
          command: ["sh", "-c"]
          args:
            - until [ "$(ls /results/shard-*/shard.toml 2>/dev/null | wc -l)" -ge "$SHARDS" ]; do sleep 30; done
          volumeMounts:
            - name: results
              mountPath: /results
      containers:
        - name: merge
          image: stewart:latest
          env:
            - name: SHARDS
              value: "10"
          command: ["sh", "-c"]
          args:
            - stewart merge $(seq -f /results/shard-%g 1 "$SHARDS") --out /results/merged
          resources:
            requests:
              cpu: "2"
              memory: 256Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: stewart-results
