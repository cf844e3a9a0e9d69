# Renders a scene as N parts with a Kubernetes Indexed Job, one pod per sample range, into a
# shared volume; then merge them (cluster/README.md):
#   kubectl apply -f cluster/k8s-indexed-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/lobe-render
#   kubectl apply -f cluster/k8s-merge-job.yaml
# The image must hold a `lobe` binary (cargo install --path . in any Rust base image); the
# volume `lobe-data` holds the scene, its meshes, and the parts. A pod ended at the Job's
# deadline or evicted gets SIGTERM: lobe writes its part, and the pod that retries the index
# resumes it.
apiVersion: batch/v1
kind: Job
metadata:
  name: lobe-render
spec:
  completionMode: Indexed
  completions: 8          # the number of parts
  parallelism: 8
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      terminationGracePeriodSeconds: 120  # time to finish the samples under way and write
      containers:
        - name: lobe
          image: lobe:latest
          env:
            - name: SCENE
              value: /data/scene.toml
            - name: SPP
              value: "4096"
            - name: PARTS
              value: "8"    # = completions
          command: ["bash", "-c"]
          args:
            - |
              set -euo pipefail
              i=$JOB_COMPLETION_INDEX
              a=$((i * SPP / PARTS)); b=$(((i + 1) * SPP / PARTS))
              mkdir -p /data/parts
              part=/data/parts/part-$i.exr
              resume=(); [[ -f $part ]] && resume=(--resume "$part")
              exec lobe render "$SCENE" --spp "$SPP" --samples "$a..$b" "${resume[@]}" -o "$part"
          resources:
            requests: {cpu: "2", memory: 2Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: lobe-data}
