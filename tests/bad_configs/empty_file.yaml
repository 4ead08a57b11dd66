# expect: empty config: expected a mapping with keys
