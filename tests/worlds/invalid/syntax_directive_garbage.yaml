# expect: invalid YAML
%YAML 1.2
%YAML 1.2
---
vehicles:
  - position: [0, 0, 1]
