# Shared volume for the shards and the merged campaign (ReadWriteMany: every pod writes its
# own shard folder).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: quadnav-data
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 5Gi
