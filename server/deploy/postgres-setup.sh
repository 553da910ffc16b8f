#!/usr/bin/env bash
# Create the PostgreSQL role and database of a jitterlab server, and print the DATABASE_URL to put in
# /etc/jitterlab/env. Run as root on the database host (Debian: apt-get install postgresql):
#   bash server/deploy/postgres-setup.sh [ROLE] [DATABASE]        (defaults: jitterlab jitterlab)
# The schema itself is made by the server (Alembic migrations at start, or `jitterlab publish`).
# Idempotent: a second run keeps the role, its password and the database.
set -euo pipefail
role="${1:-jitterlab}"
db="${2:-jitterlab}"
[[ "$role" =~ ^[a-z_][a-z0-9_]*$ && "$db" =~ ^[a-z_][a-z0-9_]*$ ]] || {
    echo "postgres-setup.sh: ROLE and DATABASE must be lower-case identifiers (got '$role', '$db')" >&2; exit 2; }
psql_as_postgres() { runuser -u postgres -- psql -v ON_ERROR_STOP=1 -qtA "$@"; }

if [[ "$(psql_as_postgres -c "SELECT 1 FROM pg_roles WHERE rolname = '$role'")" != 1 ]]; then
    password="$(openssl rand -hex 24)"
    psql_as_postgres -c "CREATE ROLE $role LOGIN PASSWORD '$password'"
    echo "created role $role"
else
    password="(unchanged: the one set at creation)"
fi
if [[ "$(psql_as_postgres -c "SELECT 1 FROM pg_database WHERE datname = '$db'")" != 1 ]]; then
    psql_as_postgres -c "CREATE DATABASE $db OWNER $role ENCODING 'UTF8' TEMPLATE template0"
    echo "created database $db"
fi
# Only the owner may use it; nobody else on the host connects to it.
psql_as_postgres -c "REVOKE ALL ON DATABASE $db FROM PUBLIC"
echo "DATABASE_URL=postgresql://$role:$password@127.0.0.1:5432/$db"
