# A quadnav campaign as a Kubernetes Indexed Job: pod i (JOB_COMPLETION_INDEX = i) runs shard
# i+1 of `completions` (`--shard auto --shard-count 8`) into the shared volume. A pod that is
# restarted runs the same command again and resumes its shard. Keep `completions` and
# `--shard-count` equal. When the Job is complete, run merge-job.yaml.
#
#   kubectl apply -f deploy/kubernetes/pvc.yaml
#   kubectl apply -f deploy/kubernetes/campaign-job.yaml
#   kubectl wait --for=condition=complete job/quadnav-campaign --timeout=24h
#   kubectl apply -f deploy/kubernetes/merge-job.yaml
#
# The image is built from deploy/Dockerfile (docker build -f deploy/Dockerfile -t quadnav .).
apiVersion: batch/v1
kind: Job
metadata:
  name: quadnav-campaign
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: shard
          image: quadnav:latest
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec quadnav campaign
              --family mixed --count 5000 --controllers se3,vrf --seed 1
              --shard auto --shard-count 8 --jobs 2
              --no-report --quiet
              --out /data/campaign/shard-$JOB_COMPLETION_INDEX
          resources:
            requests:
              cpu: "2"
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 1Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: quadnav-data
