# A Monte Carlo campaign of the ALV pitch study as a Kubernetes Indexed Job: 16 shards.
# Each pod runs deploy/shard.sh, the one command line of a shard that the Slurm recipe runs
# too (JOB_COMPLETION_INDEX is 0-based; alv-pitch's shards are numbered 1..16). Needs:
# - an image with the alv-pitch binary on its PATH (`cargo install --path alv-pitch-cli`);
# - a ConfigMap "alv-campaign" holding scenario.toml and shard.sh:
#     kubectl create configmap alv-campaign --from-file=scenario.toml --from-file=deploy/shard.sh
# - a ReadWriteMany claim "alv-results".
#   kubectl apply -f deploy/k8s-campaign.yaml
#   kubectl wait --for=condition=complete job/alv-mc --timeout=2h
# then merge, e.g. in a pod mounting the same claim:
#   alv-pitch merge /results/shards/* --out /results/campaign
# Not run on a cluster by the tests (none here): they run the pod's command with a stand-in
# binary and check the shard it asks for (docs/campaigns.md, "Beyond one machine").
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
              exec sh /config/shard.sh "$JOB_COMPLETION_INDEX" 16
          env:
            - { name: ALV_SCENARIO, value: /config/scenario.toml }
            - { name: ALV_LAW, value: both }
            - { name: ALV_RUNS, value: "100000" }
            - { name: ALV_SEED, value: "2026" }
            - { name: ALV_THREADS, value: "2" }
            - { name: ALV_SHARDS_DIR, value: /results/shards }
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
          configMap: { name: alv-campaign }
