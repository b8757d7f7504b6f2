# storage: SQLite map store.
