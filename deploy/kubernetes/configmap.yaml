# Settings of the service, read by every container through envFrom.
# Keys are the service's ROTATION_SERVICE_* environment variables
# (service/settings.py lists them with their defaults).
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
  ROTATION_SERVICE_MAX_BODY_BYTES: "33554432"
  ROTATION_SERVICE_MAX_BATCH: "1000000"
  ROTATION_SERVICE_TOLERANCE: "1e-6"
  # Batch items in flight per worker, beyond which big requests get 503: one
  # maximal batch (up to about 1.1 KB an item at the peak) fits the memory limit.
  ROTATION_SERVICE_MAX_INFLIGHT_ITEMS: "1000000"
  # Comma-separated origins; empty allows no cross-origin requests.
  ROTATION_SERVICE_CORS_ORIGINS: ""
