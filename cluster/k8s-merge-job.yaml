# Merges the parts of cluster/k8s-indexed-job.yaml once that Job is complete (Kubernetes has
# no dependency between Jobs: `kubectl wait` it first, as cluster/README.md shows).
apiVersion: batch/v1
kind: Job
metadata:
  name: lobe-merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: lobe
          image: lobe:latest
          command: ["bash", "-c", "exec lobe merge /data/parts/part-*.exr -o /data/out.exr"]
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: lobe-data}
