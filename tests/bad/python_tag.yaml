# expect: 3:7 only plain YAML data
neurosim: 1
name: !!python/object/apply:os.system ["echo pwned > /tmp/neurosim_pwned"]
