# The render client and load-test bots (issues "Render client", "Protocol and networking").
