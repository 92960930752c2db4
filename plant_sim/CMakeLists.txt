# The plant simulator (C++17): physics models apart from their transport, and the plant process.
