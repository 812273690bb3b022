# One image for every service; docker-compose.yml runs `imitate serve NAME` in each container.
FROM python:3.11-slim
WORKDIR /app
COPY pyproject.toml README.md LICENSE ./
COPY shared ./shared
COPY services ./services
RUN pip install --no-cache-dir '.[all]'
ENV PYTHONUNBUFFERED=1
ENTRYPOINT ["imitate"]
