# Settings of the service, read by every container through envFrom.
# Keys are the service's ROTATION_SERVICE_* environment variables.
apiVersion: v1
kind: ConfigMap
metadata:
  name: rotation-service-config
  labels:
    app.kubernetes.io/name: rotation-service
    app.kubernetes.io/part-of: rotation-service
data:
  ROTATION_SERVICE_HOST: "0.0.0.0"
  ROTATION_SERVICE_PORT: "8000"
  # One worker per pod: scale with replicas (the HorizontalPodAutoscaler), not processes.
  ROTATION_SERVICE_WORKERS: "1"
  ROTATION_SERVICE_LOG_LEVEL: "info"
