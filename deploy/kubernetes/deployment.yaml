apiVersion: apps/v1
kind: Deployment
metadata:
  name: rotation-service
  labels:
    app.kubernetes.io/name: rotation-service
    app.kubernetes.io/part-of: rotation-service
spec:
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: rotation-service
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: rotation-service
        app.kubernetes.io/part-of: rotation-service
    spec:
      automountServiceAccountToken: false
      # Long enough for the preStop pause plus uvicorn's graceful shutdown.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: rotation-service
      containers:
        - name: rotation-service
          image: rotation-service:0.1.0
          imagePullPolicy: IfNotPresent
          ports:
            - name: http
              containerPort: 8000
              protocol: TCP
          envFrom:
            - configMapRef:
                name: rotation-service-config
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 2
            failureThreshold: 30
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 3
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            # Parsing and validating a maximal batch holds the event loop for 1.3 to 1.8 s.
            timeoutSeconds: 5
            failureThreshold: 3
          lifecycle:
            preStop:
              # Let the endpoints controller take the pod out of the Service
              # before SIGTERM starts the shutdown.
              exec:
                command: ["python", "-c", "import time; time.sleep(5)"]
          resources:
            requests:
              cpu: 250m
              memory: 256Mi
            limits:
              cpu: "1"
              # MEMORY_LIMIT_MIB (1280, in the ConfigMap) caps the worker below this. Four
              # concurrent 1,000,000-quaternion conversions peaked at 473 MiB for the
              # server and its pool process together (benchmarks/bench_request_path.py).
              memory: 1536Mi
          securityContext:
            runAsNonRoot: true
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            privileged: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: tmp
              mountPath: /tmp
      volumes:
        # The root file system is read-only. The service writes nothing today; a small
        # in-memory /tmp keeps Python's tempfile working should a library need it.
        - name: tmp
          emptyDir:
            medium: Memory
            sizeLimit: 16Mi
