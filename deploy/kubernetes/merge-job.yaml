# Merges the shards written by campaign-job.yaml into /data/campaign/merged (flights.csv and
# campaign.json byte-identical to the unsharded campaign, plus campaign.html and figures).
# It refuses missing, duplicated or foreign shards.
apiVersion: batch/v1
kind: Job
metadata:
  name: quadnav-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: quadnav:latest
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c"]
          args:
            - exec quadnav merge /data/campaign/shard-* --out /data/campaign/merged
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: quadnav-data
