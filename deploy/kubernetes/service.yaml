apiVersion: v1
kind: Service
metadata:
  name: rotation-service
  labels:
    app.kubernetes.io/name: rotation-service
    app.kubernetes.io/part-of: rotation-service
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: rotation-service
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
