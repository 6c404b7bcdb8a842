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
  # Big requests run in one pool process per worker; the bodies running or waiting
  # there may take 64 MiB in all, beyond which a big request gets 503 unread.
  ROTATION_SERVICE_POOL_WORKERS: "1"
  ROTATION_SERVICE_POOL_BUDGET_MIB: "64"
  # The worker's memory ceiling, under the container's 1536Mi limit: work beyond it
  # is a 413, never an OOM kill (448 MiB for the event loop, the rest for the pool).
  ROTATION_SERVICE_MEMORY_LIMIT_MIB: "1280"
  # Comma-separated origins; empty allows no cross-origin requests.
  ROTATION_SERVICE_CORS_ORIGINS: ""
