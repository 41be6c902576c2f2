# A sensor variant is just a YAML: the larger TacTip with 331 pins (10 hexagonal rings).
defaults:
  - /sensor/tactip_sim@_here_
  - _self_
name: tactip_331
pin_rings: 10
pin_length_mm: 2.0
