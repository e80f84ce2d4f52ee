"""Links: byte transports (udpout, udpin, tcpin, serial, tcp client) and MAVLink framing over them."""
