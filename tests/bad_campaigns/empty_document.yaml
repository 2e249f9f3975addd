# expect: 1:1 (top level)
# nothing but comments
# nothing here
