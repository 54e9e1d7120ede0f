# expect: 1:1 expected a mapping
- just a list
