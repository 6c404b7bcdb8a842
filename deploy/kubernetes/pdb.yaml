apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: rotation-service
  labels:
    app.kubernetes.io/name: rotation-service
    app.kubernetes.io/part-of: rotation-service
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: rotation-service
