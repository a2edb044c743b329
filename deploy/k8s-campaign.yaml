# A Monte Carlo campaign of the ALV pitch study as a Kubernetes Indexed Job: 16 shards.
# JOB_COMPLETION_INDEX is 0-based; alv-pitch's shards are numbered 1..16.
# Needs an image with the alv-pitch binary (e.g. built from `cargo build --release -p alv-pitch-cli`),
# a ConfigMap "alv-scenario" holding scenario.toml and a ReadWriteMany claim "alv-results".
#   kubectl apply -f deploy/k8s-campaign.yaml
#   kubectl wait --for=condition=complete job/alv-mc --timeout=2h
# then merge, e.g. in a pod mounting the same claim:
#   alv-pitch merge /results/shard-* --out /results/campaign
apiVersion: batch/v1
kind: Job
metadata:
  name: alv-mc
spec:
  completions: 16
  parallelism: 16
  completionMode: Indexed
  backoffLimit: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: alv-pitch:0.1.0
          command:
            - sh
            - -c
            - >-
              K=$((JOB_COMPLETION_INDEX + 1)) &&
              alv-pitch --scenario /config/scenario.toml monte-carlo --law both
              --runs 100000 --seed 2026 --threads 2
              --shard "${K}/16" --out "/results/shard-${K}"
          resources:
            requests: { cpu: "2", memory: 1Gi }
            limits: { cpu: "2", memory: 2Gi }
          volumeMounts:
            - { name: results, mountPath: /results }
            - { name: config, mountPath: /config }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: alv-results }
        - name: config
          configMap: { name: alv-scenario }
