# The production monitor's alerts for ferrobot serve's /metrics (Prometheus alerting rules).
# The thresholds are the server's own (ferrobot_server::AlertThresholds::default(), which the
# server also evaluates once a second and shows on the dashboard): a test checks that the two
# agree, and `promtool check rules deploy/prometheus/alerts.yml` accepts this file.
# The server raises its alerts at once; here the sampled signals must hold for a minute first.
groups:
  - name: ferrobot
    rules:
      - alert: PerceptionRateLow
        expr: ferrobot_perception_rate_hz < 25
        for: 1m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.robot }}: perception at {{ $value }} Hz, below 25 Hz"
      - alert: PlanningSlow
        expr: ferrobot_planning_last_seconds > 1
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.robot }}: the last plan took {{ $value }} s, over 1 s"
      - alert: TaskSuccessRateLow
        expr: ferrobot_task_success_ratio < 0.8
        labels:
          severity: critical
        annotations:
          summary: "{{ $labels.robot }}: {{ $value | humanizePercentage }} of the last 20 tasks succeeded, below 80 %"
      - alert: ProcessCpuHigh
        expr: ferrobot_process_cpu_ratio > 0.9
        for: 1m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.instance }}: CPU at {{ $value | humanizePercentage }}, over 90 %"
      - alert: ProcessMemoryHigh
        expr: ferrobot_process_memory_ratio > 0.85
        for: 1m
        labels:
          severity: critical
        annotations:
          summary: "{{ $labels.instance }}: memory at {{ $value | humanizePercentage }}, over 85 %"
