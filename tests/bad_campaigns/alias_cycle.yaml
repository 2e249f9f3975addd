# expect: 4:21 (top level)
# an alias inside the node its anchor names: a cycle
name: cycle
description: &d [1, *d]
