mechanisms: []
