# expect: 3:1 (top level)
# the document is a list, not a mapping
- name: bad
- scene: {}
