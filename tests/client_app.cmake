# Tests of throng-client (client/app): snapshots, live server, bad servers.
